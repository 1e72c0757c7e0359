//! # psi-render
//!
//! An unstructured tetrahedral volume renderer built on [`psi_lookup`]'s
//! partial pre-integration (Moreland & Angel 2004): one ray per pixel,
//! exact cell-to-cell traversal by face adjacency, segments split at
//! transfer-function control points so τ and C stay linear, every segment
//! integrated with [`psi_lookup::PsiTable::integrate_batch`], front-to-back
//! compositing over black.
//!
//! ```no_run
//! use psi_render::{camera::Camera, mesh, tf::TransferFunction, traverse::Scene, integrate};
//! # fn main() -> Result<(), psi_render::Error> {
//! let mesh = mesh::read("cube.vtu".as_ref(), "density")?;
//! let tf = TransferFunction::load("tf.json".as_ref())?;
//! let scene = Scene::new(&mesh)?;
//! let camera = Camera::new([3.0, 2.0, 4.0], [0.0; 3], [0.0, 1.0, 0.0], 30.0)?;
//! let (image, stats) = integrate::render(&scene, &tf, &camera, 512, 512, psi_lookup::PsiTable::embedded())?;
//! psi_render::image::write_png("out.png".as_ref(), &image)?;
//! # let _ = stats; Ok(()) }
//! ```
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]
#![allow(clippy::needless_range_loop)]

pub mod camera;
pub mod cli;
mod error;
pub mod generate;
pub mod image;
pub mod integrate;
pub mod mesh;
mod overlap;
pub mod reference;
pub mod tf;
pub mod traverse;

pub use error::Error;
