//! Curves (the curves-and-surfaces chapter): cubic segments in every classic form through
//! one basis-matrix evaluator (`basis`), rational B-splines for exact conics (`nurbs`),
//! adaptive flattening to a tolerance with a proven bound (`flatten`), and curves as scene
//! content with the polylines, dashes, ribbons and tubes they are drawn as (`shape`).

pub mod basis;
pub mod flatten;
pub mod nurbs;
pub mod shape;

pub use basis::{Basis, Cubic};
pub use nurbs::Nurbs;
pub use shape::{Curve, CurveBasis, CurveDesc, CurveStyle, LineMode};
