//! Library errors, one `thiserror` enum per area. The binary wraps them with
//! `anyhow` context; the library never panics on user data.

pub use crate::cloud::CloudError;
