//! The solid primitives the field's robot and scene formats share: URDF's collision elements
//! and MoveIt's collision objects are spheres, cylinders and boxes (URDF adds capsules), each
//! in its own frame with the axis of a cylinder or capsule along z, centred on its origin.

/// A solid primitive in its own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Solid {
    /// A ball of this radius.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// A cylinder of this radius whose straight part has this length along z, capped by half
    /// balls (URDF only).
    Capsule {
        /// Radius.
        radius: f64,
        /// Length of the straight part along z.
        length: f64,
    },
    /// A cylinder along z.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Length along z.
        length: f64,
    },
    /// A box of these half extents.
    Cuboid {
        /// Half of the box's size along x, y, z.
        half: [f64; 3],
    },
}
