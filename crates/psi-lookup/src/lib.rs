//! # psi-lookup
//!
//! Kenneth Moreland's *partial pre-integration* for volume rendering of
//! unstructured (tetrahedral) meshes, as a crate a renderer can depend on.
//!
//! A ray crosses a cell over a length D; attenuation τ and color C vary
//! linearly from the back face (τ_b, C_b) to the front face (τ_f, C_f). The
//! light leaving the front face is (Moreland's Eq. 1.5)
//!
//! ```text
//! I = I0·ζ + C_b·(Ψ − ζ) + C_f·(1 − Ψ),     ζ = exp(−(τ_bD + τ_fD)/2)
//! Ψ(a, b) = ∫₀¹ exp(−b·u + (b − a)·u²/2) du,  a = τ_bD, b = τ_fD
//! ```
//!
//! Ψ depends on two numbers only, so it is integrated once into a table
//! (by `psi-bake`) and looked up here.
//!
//! ```
//! use psi_lookup::{PsiTable, RayAccumulator, Segment};
//!
//! let table = PsiTable::embedded();              // 512², max error ≤ 3e-6
//! let mut ray = RayAccumulator::new();
//! for segment in [
//!     Segment { length: 0.5, tau_back: 2.0, tau_front: 0.5,
//!               color_back: [1.0, 0.2, 0.0], color_front: [0.0, 0.2, 1.0] },
//!     Segment { length: 1.0, tau_back: 0.0, tau_front: 3.0,
//!               color_back: [1.0, 1.0, 1.0], color_front: [1.0, 1.0, 1.0] },
//! ] {
//!     ray.add(&table.integrate(&segment));       // front to back
//!     if ray.is_opaque(1e-4) { break; }
//! }
//! assert!(ray.transmittance < 1.0 && ray.color[2] > 0.0);
//! ```
//!
//! ## Symbols
//!
//! | paper      | code                           |
//! |------------|--------------------------------|
//! | D          | `length`                       |
//! | τ_b, τ_f   | `tau_back`, `tau_front`        |
//! | τ_bD, τ_fD | `tau_back_d`, `tau_front_d`    |
//! | C_b, C_f   | `color_back`, `color_front`    |
//! | ζ          | [`zeta`], `transmittance`      |
//! | Ψ          | [`PsiTable::psi`], [`exact::psi`] |
//! | γ          | [`mapping::AxisMapping::gamma`] |
//!
//! ## What is where
//!
//! - [`PsiTable`]: loading ([`PsiTable::embedded`], [`PsiTable::load`],
//!   [`PsiTable::from_bytes`]), bilinear lookup, segments, batches.
//! - [`exact`]: the closed form in f64, relative error ≤ 1e-12.
//! - [`mapping`]: the axis mapping, the one definition the baker uses too.
//! - [`format`](mod@format): the `.psit` and OpenEXR formats.
//! - [`Kernel`]: which SIMD backend runs batch calls.
//! - [`SegmentBatch`], [`LightBatch`]: a batch as borrowed slices;
//!   [`SegmentArrays`]: an owned batch in the layout the kernels run fastest on.

#![warn(missing_docs)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

pub mod batch;
pub mod error;
pub mod exact;
pub mod format;
mod kernels;
pub mod mapping;
pub mod segment;
mod table;

pub use batch::{BatchError, LightBatch, SegmentArrays, SegmentBatch};
pub use error::TableError;
pub use format::{Precision, TableMeta};
pub use kernels::Kernel;
pub use mapping::AxisMapping;
pub use segment::{composite_front_to_back, zeta, RayAccumulator, Segment, SegmentLight};
pub use table::PsiTable;

/// Largest table side either format accepts.
pub const MAX_SIDE: usize = 8192;
/// Largest number of entries either format accepts (64 MiB of f32).
pub const MAX_ENTRIES: usize = 1 << 24;
