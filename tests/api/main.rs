//! Integration tests over a real port with a real SQLite file: one binary, one module per resource.

mod cameras;
mod captures;
mod devices;
mod fingerprints;
mod frames;
mod health;
mod helpers;
mod hotelpitt;
mod llrp;
mod objects;
mod openapi;
mod readers;
mod readings;
mod restart;
mod sites;
mod stream;
mod tracking;
