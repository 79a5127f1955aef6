//! Real reader protocols: tag reads arriving from RFID readers on the network.

pub mod llrp;
