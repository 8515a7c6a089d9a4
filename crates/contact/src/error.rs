//! The one error type of this crate.

use softgrasp_message::Num;
use thiserror::Error;

/// Everything that can go wrong when building an object or contact model, or evaluating
/// contacts on a state. Messages count fingers from 1; the `finger` fields are indices from 0.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ContactError {
    /// A number that must be finite is not (NaN or infinite).
    #[error("{what} is not finite")]
    NonFinite {
        /// What the number is.
        what: &'static str,
    },
    /// A plane normal is (numerically) of zero length.
    #[error("plane {plane} has a normal of zero length")]
    ZeroNormal {
        /// Index of the plane in the input.
        plane: usize,
    },
    /// A face does not lie at a positive distance from the object origin (the centre of mass
    /// must lie strictly inside the object).
    #[error("face {face} has offset {} <= 0: the origin is not strictly inside the object", Num(*.offset))]
    OriginNotInside {
        /// Index of the face.
        face: usize,
        /// Its offset `Y_f` along the outward normal.
        offset: f64,
    },
    /// The half-spaces do not bound a finite polyhedron.
    #[error("the planes do not bound a finite polyhedron")]
    Unbounded,
    /// A plane does not touch the polyhedron in a face of positive area, or repeats another.
    #[error("plane {plane} is redundant: it is not a face of positive area of the polyhedron")]
    RedundantPlane {
        /// Index of the plane in the input.
        plane: usize,
    },
    /// An input has more elements than its construction handles in bounded time
    /// ([`crate::MAX_FACES`], [`crate::MAX_SECTION_SIDES`], [`crate::MAX_VERTICES`]).
    #[error("{found} {what} given, more than the {max} supported")]
    TooMany {
        /// What was counted.
        what: &'static str,
        /// How many were given.
        found: usize,
        /// The most accepted.
        max: usize,
    },
    /// The vertices do not span a solid (fewer than four, or all coplanar).
    #[error("the vertex set does not span a solid (fewer than 4 points or all coplanar)")]
    Degenerate,
    /// A vertex is not a corner of the convex hull of the set (it lies inside the hull, on a
    /// face or an edge, or repeats another vertex).
    #[error("vertex {vertex} is not a corner of the convex hull: the set is not convex")]
    NotConvex {
        /// Index of the vertex in the input.
        vertex: usize,
    },
    /// The external angles of a prism cross-section do not describe a convex polygon.
    #[error("external angles must each lie in (0, pi) and sum to 2 pi (within 0.01); sum is {}", Num(*.sum))]
    InvalidExternalAngles {
        /// Their sum.
        sum: f64,
    },
    /// A physical parameter is out of its range.
    #[error("{name} = {} is out of range ({expected})", Num(*.value))]
    InvalidParameter {
        /// Its name (for a fingertip: the field of [`crate::Fingertip`]).
        name: &'static str,
        /// Its value.
        value: f64,
        /// The admissible range, in words.
        expected: &'static str,
    },
    /// A finger refers to a face the object does not have.
    #[error("finger {} presses face {face}, but the object has {faces} faces", .finger + 1)]
    NoSuchFace {
        /// Index of the finger (from 0; messages count from 1).
        finger: usize,
        /// The face it names.
        face: usize,
        /// How many faces the object has.
        faces: usize,
    },
    /// An input has the wrong size.
    #[error("{what}: expected {expected}, found {found}")]
    DimensionMismatch {
        /// Which input.
        what: &'static str,
        /// The size required.
        expected: usize,
        /// The size given.
        found: usize,
    },
    /// `Δr_i ≥ r_i`: the fingertip no longer touches its face.
    #[error("finger {} lost contact (delta_r = {} >= radius {})", .finger + 1, Num(*.delta_r), Num(*.radius))]
    ContactLost {
        /// Index of the finger (from 0; messages count from 1).
        finger: usize,
        /// Its `Δr_i`.
        delta_r: f64,
        /// Its radius `r_i`.
        radius: f64,
    },
    /// `Δr_i ≤ 0`: the fingertip centre reached the face plane (the hemisphere is fully
    /// compressed, outside the model's validity).
    #[error("finger {} is compressed through (delta_r = {} <= 0)", .finger + 1, Num(*.delta_r))]
    Overcompressed {
        /// Index of the finger (from 0; messages count from 1).
        finger: usize,
        /// Its `Δr_i`.
        delta_r: f64,
    },
    /// The contact point left its face polygon (or came closer to an edge than the margin).
    #[error("finger {} left face {face} (its contact point is {} m inside the edges, below the margin)", .finger + 1, Num(*.margin))]
    OutsideFace {
        /// Index of the finger (from 0; messages count from 1).
        finger: usize,
        /// The face it presses.
        face: usize,
        /// Distance inside the polygon's edges (negative outside).
        margin: f64,
    },
}

impl ContactError {
    /// The variant's name, e.g. `"ContactLost"`, for machine-readable reports.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::NonFinite { .. } => "NonFinite",
            Self::ZeroNormal { .. } => "ZeroNormal",
            Self::OriginNotInside { .. } => "OriginNotInside",
            Self::Unbounded => "Unbounded",
            Self::RedundantPlane { .. } => "RedundantPlane",
            Self::TooMany { .. } => "TooMany",
            Self::Degenerate => "Degenerate",
            Self::NotConvex { .. } => "NotConvex",
            Self::InvalidExternalAngles { .. } => "InvalidExternalAngles",
            Self::InvalidParameter { .. } => "InvalidParameter",
            Self::NoSuchFace { .. } => "NoSuchFace",
            Self::DimensionMismatch { .. } => "DimensionMismatch",
            Self::ContactLost { .. } => "ContactLost",
            Self::Overcompressed { .. } => "Overcompressed",
            Self::OutsideFace { .. } => "OutsideFace",
        }
    }

    /// The finger an error concerns (index from 0), if it concerns one.
    pub fn finger(&self) -> Option<usize> {
        match self {
            Self::NoSuchFace { finger, .. }
            | Self::ContactLost { finger, .. }
            | Self::Overcompressed { finger, .. }
            | Self::OutsideFace { finger, .. } => Some(*finger),
            _ => None,
        }
    }
}
