//! HTTP router and server lifecycle.
