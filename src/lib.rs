pub use stewart_core as core;
