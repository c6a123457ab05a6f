//! Statistics: of a height field ([`height`]: rms height ℓ, rms gradient ḡ, PSD C(q), Hurst
//! exponent H), of a sample of values ([`sample`]: moments, mean and standard error, Student-t
//! intervals, least-squares fits) and histograms as probability densities ([`histogram`]), and the scale below which a
//! scanning probe's tip limits a measured map ([`reliability`]).
//! Every public item is re-exported here, so `gfmd::stats::moments` and the like name them.

pub mod height;
pub mod histogram;
pub mod reliability;
pub mod sample;

pub use height::{hurst_from_psd, radial_psd, rms_slope_fd, PsdBin, SurfaceStats, SurfaceStatsRow};
pub use histogram::{
    density_spread, density_standard_errors, linear_histogram, log_histogram,
    whole_node_log_histogram, Bin, LinearCounts, RunDensity,
};
pub use reliability::{min_curvature_x, reliability_cutoff, Reliability, SAFETY_FACTOR};
pub use sample::{
    gaussian_fit, linear_fit, mean_and_standard_error, mean_interval_95, moments, student_t_975,
    weighted_linear_fit, Moments,
};
