//! lubeopt — optimization and design exploration for engine main bearings in mixed lubrication.
//!
//! The crate is layered so that each layer knows only the ones below it:
//! - [`oil`]: viscosity models (Vogel, Barus, Cross), the oil database, SAE J300 grades, fitting.
//! - [`surface`]: rough-surface models (Patir–Cheng flow and shear factors, Greenwood–Tripp contact).
//! - [`elastic`]: compliance models of the bearing surfaces (thin elastic layer on a rigid
//!   backing); they know pressures and displacements, not films.
//! - [`film`]: one bearing's oil film — grid, film thickness, mass-conserving average Reynolds
//!   solver, forces, friction, flows, sensitivities, and steady equilibrium under a load.
//! - [`cycle`]: one bearing through engine cycles of a load diagram until periodic.
//! - [`engine`]: engine geometry, slider-crank forces, cylinder pressure, determinate loads.
//! - [`crankshaft`]: the flexible crankshaft as a Timoshenko beam, Craig–Bampton reduction.
//! - [`crank_train`]: the reduced crankshaft on its main-bearing films over engine cycles.
//! - [`study`]: study files, runs of operating conditions, result writers.
//! - [`endurance`]: endurance-cycle weighting over operating conditions.
//! - [`optimize`]: generic optimizers (NSGA-II, SQP, Nelder–Mead), designs of experiments and
//!   the resumable evaluation archive; it knows a simulation only through a trait.
//! - [`parallel`]: keeping the thread pool's idle cores polling through a run of short forks.
//!
//! Everything inside the library is SI; engineering units appear only at the I/O boundary.
#![warn(missing_docs)]

pub mod crank_train;
pub mod crankshaft;
pub mod cycle;
pub mod elastic;
pub mod endurance;
pub mod engine;
pub mod film;
pub mod oil;
pub mod optimize;
pub mod output;
pub mod parallel;
pub mod study;
pub mod surface;
