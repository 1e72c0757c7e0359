//! Library behind the `psi-bake` command: quadrature of Ψ, baking grids,
//! verifying tables against the closed form, and plotting them.

#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

pub mod bake;
pub mod cli;
pub mod gk;
#[cfg(target_arch = "x86_64")]
mod lanes;
pub mod plot;
pub mod quadrature;
pub mod simd;
pub mod verify;

/// Why a bake failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BakeError {
    /// Ctrl-C or another cancellation.
    #[error("interrupted")]
    Interrupted,
    /// An entry did not reach its error target.
    #[error("quadrature did not converge at τ_bD = {tau_back_d}, τ_fD = {tau_front_d} (error estimate {error:e})")]
    NotConverged {
        /// τ_bD of the entry.
        tau_back_d: f64,
        /// τ_fD of the entry.
        tau_front_d: f64,
        /// The estimate reached.
        error: f64,
    },
    /// The table could not be built or written.
    #[error(transparent)]
    Table(#[from] psi_lookup::TableError),
}

pub use rayon::ThreadPool;

/// A rayon pool of `threads` workers (0: one per core), the pool `psi-bake`
/// bakes in; exposed so tests can check that the output does not depend on it.
pub fn thread_pool(threads: usize) -> Result<ThreadPool, rayon::ThreadPoolBuildError> {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build()
}
