//! Domains shared by the geometry crate's integration tests.

use nalgebra::Point2;
use rbsm_geometry::{Domain, Hole, Outline};

/// A 60 × 30 mm plate with a circular and a triangular hole.
pub fn plate_with_holes() -> Domain {
    Domain::try_new(
        Outline::Rectangle {
            min: Point2::new(0.0, 0.0),
            max: Point2::new(60.0, 30.0),
        },
        vec![
            Hole::Circle {
                centre: Point2::new(20.0, 15.0),
                radius: 5.0,
            },
            Hole::Polygon {
                vertices: vec![
                    Point2::new(40.0, 10.0),
                    Point2::new(48.0, 12.0),
                    Point2::new(44.0, 20.0),
                ],
            },
        ],
    )
    .unwrap()
}

/// An L-shaped polygon with 50 mm legs, 25 mm wide.
pub fn l_shape() -> Domain {
    Domain::try_new(
        Outline::Polygon {
            vertices: vec![
                Point2::new(0.0, 0.0),
                Point2::new(50.0, 0.0),
                Point2::new(50.0, 25.0),
                Point2::new(25.0, 25.0),
                Point2::new(25.0, 50.0),
                Point2::new(0.0, 50.0),
            ],
        },
        vec![],
    )
    .unwrap()
}
