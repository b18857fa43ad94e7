//! Curves (the curves-and-surfaces chapter, first step): cubic segments in every classic
//! form through one basis-matrix evaluator (`basis`), rational B-splines for exact conics
//! (`nurbs`), and adaptive flattening to a tolerance with a proven bound (`flatten`). Pure
//! CPU code; drawing them comes next.

pub mod basis;
pub mod flatten;
pub mod nurbs;

pub use basis::{Basis, Cubic};
pub use nurbs::Nurbs;
