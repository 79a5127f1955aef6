//! Integration tests over a real port with a real SQLite file: one binary, one module per resource.

mod captures;
mod fingerprints;
mod health;
mod helpers;
// mod hotelpitt;
mod objects;
mod openapi;
mod readers;
mod readings;
mod restart;
mod sites;
mod stream;
