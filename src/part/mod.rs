//! Parts and assemblies: STEP, URDF, STL, OBJ and planar profiles in; rigid bodies out.

pub mod body;
pub mod check;
pub mod dxf;
pub mod extrude;
pub mod hull;
pub mod load;
pub mod mesh;
pub mod meshio;
pub mod polygon;
pub mod primitive;
pub mod profile;
pub mod resolve;
pub mod section;
pub mod step;
pub mod units;
pub mod urdf;

pub use body::{Assembly, Body, Component, GeometrySource};
pub use load::{load, load_with_info, LoadOptions, Loaded};
pub use mesh::{MassProperties, TriMesh};
pub use polygon::{Polygon, PolygonError};
pub use primitive::Tessellation;
pub use profile::{
    load_profile, load_profile_or_section, load_profile_or_section_with, read_profile, PolygonDoc,
    Profile,
};
pub use section::Section;
pub use step::{StepInfo, StepOptions};
pub use units::LengthUnit;
