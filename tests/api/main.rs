//! Integration tests over a real port with a real SQLite file: one binary, one module per resource.

mod auth;
mod backup;
mod cameras;
mod captures;
mod devices;
mod fingerprints;
mod floorplans;
mod frames;
mod health;
mod helpers;
mod hotelpitt;
#[path = "../support/listening.rs"]
mod listening;
mod llrp;
#[path = "../support/llrp_emulator.rs"]
mod llrp_emulator;
mod memory;
mod mqtt;
mod objects;
mod openapi;
mod readers;
mod readings;
mod references;
mod restart;
mod sites;
mod stream;
mod teaching;
mod tracking;
mod transfer;
