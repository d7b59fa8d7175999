//! accrete-service: the sweep service.

pub mod storage;
