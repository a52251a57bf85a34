//! The GPU passes an engine records: the seeds' GPU form, the coverage build, the
//! hatching pass, the outline and the baselines.

pub mod baseline;
pub mod coverage;
pub mod hatch;
pub mod outline;
pub mod seed_gpu;
