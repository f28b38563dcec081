//! Rigid shapes that grains touch: spheres, and prisms — a convex cross-section (rectangle,
//! circle or polygon) in the body's x–z plane extruded along its y axis. A box, a cylinder (the
//! thesis' drag rod) and a wedge (its group I heads, a trapezoid extruded sideways) are all
//! prisms. A prism is the product of its section and an interval, so the point of it nearest to
//! any point is the section's nearest point together with the interval's, which makes faces,
//! edges and corners all come out of one rule.
//!
//! Everything is in the body frame: the shape's centre at the origin.

use super::vec3::{M3, V3};

/// The turn that lays a prism extruded along its y flat, its extrusion upright and its
/// section's z across: (x, y, z) → (x, −z, y) ([`Solid::tapered_block`]).
pub const LYING_FLAT: M3 = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]];

/// A convex cross-section in the body's (x, z) plane.
#[derive(Clone, Debug, PartialEq)]
pub enum Section {
    /// |x| ≤ `half[0]`, |z| ≤ `half[1]`.
    Rect {
        half: [f64; 2],
    },
    Circle {
        radius: f64,
    },
    /// Convex polygon, vertices counter-clockwise in (x, z).
    Polygon {
        vertices: Vec<[f64; 2]>,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub enum Solid {
    Sphere {
        radius: f64,
    },
    /// `section` extruded over |y| ≤ `half_length`.
    Prism {
        section: Section,
        half_length: f64,
    },
}

/// Signed distance from a point to a shape (negative inside) and the outward unit normal at its
/// nearest surface point (from the surface towards the point when outside).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nearest {
    pub distance: f64,
    pub normal: V3,
}

impl Section {
    /// Signed distance and outward normal in 2D.
    fn nearest(&self, p: [f64; 2]) -> (f64, [f64; 2]) {
        match self {
            Section::Rect { half } => {
                let q = [p[0].abs() - half[0], p[1].abs() - half[1]];
                let sx = if p[0] < 0.0 { -1.0 } else { 1.0 };
                let sz = if p[1] < 0.0 { -1.0 } else { 1.0 };
                if q[0] > 0.0 && q[1] > 0.0 {
                    let d = (q[0] * q[0] + q[1] * q[1]).sqrt();
                    (d, [sx * q[0] / d, sz * q[1] / d])
                } else if q[0] > q[1] {
                    (q[0], [sx, 0.0])
                } else {
                    (q[1], [0.0, sz])
                }
            }
            Section::Circle { radius } => {
                let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
                if r < 1e-300 {
                    return (-radius, [0.0, 1.0]);
                }
                (r - radius, [p[0] / r, p[1] / r])
            }
            Section::Polygon { vertices } => polygon_nearest(vertices, p),
        }
    }

    /// Radius of the circle about the origin that holds the section.
    fn bound(&self) -> f64 {
        match self {
            Section::Rect { half } => (half[0] * half[0] + half[1] * half[1]).sqrt(),
            Section::Circle { radius } => *radius,
            Section::Polygon { vertices } => vertices.iter().map(|v| (v[0] * v[0] + v[1] * v[1]).sqrt()).fold(0.0, f64::max),
        }
    }

    /// Area and the second moments ∫x², ∫z² over the section (for inertia).
    fn moments(&self) -> (f64, f64, f64) {
        match self {
            Section::Rect { half } => {
                let a = 4.0 * half[0] * half[1];
                (a, a * half[0] * half[0] / 3.0, a * half[1] * half[1] / 3.0)
            }
            Section::Circle { radius } => {
                let a = std::f64::consts::PI * radius * radius;
                (a, a * radius * radius / 4.0, a * radius * radius / 4.0)
            }
            Section::Polygon { vertices } => {
                // Green's theorem over the edges.
                let (mut a, mut ixx, mut izz) = (0.0, 0.0, 0.0);
                for i in 0..vertices.len() {
                    let (p, q) = (vertices[i], vertices[(i + 1) % vertices.len()]);
                    let c = p[0] * q[1] - q[0] * p[1];
                    a += c / 2.0;
                    ixx += c * (p[0] * p[0] + p[0] * q[0] + q[0] * q[0]) / 12.0;
                    izz += c * (p[1] * p[1] + p[1] * q[1] + q[1] * q[1]) / 12.0;
                }
                (a, ixx, izz)
            }
        }
    }
}

/// Signed distance to a convex counter-clockwise polygon and the outward normal.
fn polygon_nearest(v: &[[f64; 2]], p: [f64; 2]) -> (f64, [f64; 2]) {
    let n = v.len();
    let mut inside = true;
    let (mut best_in, mut normal_in) = (f64::NEG_INFINITY, [0.0, 1.0]);
    let (mut best_out, mut normal_out) = (f64::INFINITY, [0.0, 1.0]);
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        let e = [b[0] - a[0], b[1] - a[1]];
        let len = (e[0] * e[0] + e[1] * e[1]).sqrt();
        // Outward normal of a counter-clockwise edge in (x, z).
        let out = [e[1] / len, -e[0] / len];
        let side = (p[0] - a[0]) * out[0] + (p[1] - a[1]) * out[1];
        if side > 0.0 {
            inside = false;
        }
        if side > best_in {
            best_in = side;
            normal_in = out;
        }
        // Distance to the edge as a segment.
        let t = (((p[0] - a[0]) * e[0] + (p[1] - a[1]) * e[1]) / (len * len)).clamp(0.0, 1.0);
        let c = [a[0] + t * e[0], a[1] + t * e[1]];
        let d = [p[0] - c[0], p[1] - c[1]];
        let dist = (d[0] * d[0] + d[1] * d[1]).sqrt();
        if dist < best_out {
            best_out = dist;
            normal_out = if dist > 1e-300 { [d[0] / dist, d[1] / dist] } else { out };
        }
    }
    if inside {
        (best_in, normal_in)
    } else {
        (best_out, normal_out)
    }
}

impl Solid {
    /// A cylinder of `diameter` and `length`, its axis along the body's y.
    pub fn cylinder(diameter: f64, length: f64) -> Solid {
        Solid::Prism { section: Section::Circle { radius: diameter / 2.0 }, half_length: length / 2.0 }
    }

    /// A box of sides `size` (x, y, z).
    pub fn cuboid(size: V3) -> Solid {
        Solid::Prism { section: Section::Rect { half: [size[0] / 2.0, size[2] / 2.0] }, half_length: size[1] / 2.0 }
    }

    /// A block tapered in plan, lying flat: `length` along x, `height` along z, its width (y)
    /// running linearly from `width_back` at x = −length/2 to `width_front` at +length/2 — a
    /// segment of a body tapered in the coronal plane, whose sides then run on into the next
    /// segment's instead of stepping at every joint. Its trapezoid (a triangle where a width is
    /// zero) is a prism's section, so the solid is built with the extrusion along the height:
    /// place it turned by the returned rotation (solid y → z, solid z → −y) before its own pose.
    pub fn tapered_block(length: f64, width_back: f64, width_front: f64, height: f64) -> (Solid, M3) {
        let (x, b, f) = (length / 2.0, width_back / 2.0, width_front / 2.0);
        // Counter-clockwise in the section's (x, z'), z' being the block's width.
        let mut vertices = vec![[-x, -b], [x, -f]];
        if f > 0.0 {
            vertices.push([x, f]);
        }
        if b > 0.0 {
            vertices.push([-x, b]);
        }
        (Solid::Prism { section: Section::Polygon { vertices }, half_length: height / 2.0 }, LYING_FLAT)
    }

    /// The thesis' group I wedge heads (Fig. 65 A), moving along +x: height `height`, width
    /// `width` (y), a flat base and a vertical trailing face, the leading face at `alpha` (rad)
    /// to the base, and the side (x–z) area fixed at `height × mean_length` whatever `alpha`:
    /// the base is `mean_length + height / (2 tan α)` long, the top `mean_length − height / (2 tan α)`.
    /// α < 90° leans the leading face back over the base (a ramp); α > 90° overhangs it.
    /// The section is centred on its bounding box.
    pub fn wedge(alpha: f64, height: f64, width: f64, mean_length: f64) -> Result<Solid, crate::DemError> {
        let shift = height / (2.0 * alpha.tan());
        let (base, top) = (mean_length + shift, mean_length - shift);
        if !(alpha > 0.0 && alpha < std::f64::consts::PI) || base <= 0.0 || top <= 0.0 {
            return Err(crate::DemError::Shape(format!(
                "a wedge of angle {:.0}° needs a mean length above {:.1} mm (got {:.1} mm)",
                alpha.to_degrees(),
                1e3 * shift.abs(),
                1e3 * mean_length
            )));
        }
        // Trailing face at x = 0; the leading corners at x = base (bottom) and x = top (top).
        let pts = [[0.0, 0.0], [base, 0.0], [top, height], [0.0, height]];
        let (x_lo, x_hi) = (0.0, base.max(top));
        let c = [(x_lo + x_hi) / 2.0, height / 2.0];
        let vertices = pts.iter().map(|p| [p[0] - c[0], p[1] - c[1]]).collect();
        Ok(Solid::Prism { section: Section::Polygon { vertices }, half_length: width / 2.0 })
    }

    /// The thesis' group II heads (Fig. 65 B, 70), moving along +x: height `height`, width
    /// `width` (y), `length` from the vertical trailing face to the leading edge, which stands
    /// `edge_height` above the base (0 … height / 2), an upper and a lower inclined face running
    /// back from it to a distance `face_start` from the trailing face (the same for both), set so
    /// the side area is `side_area`: ½ (face_start + length) height. At `edge_height` 0 the lower
    /// face is the base (the group I wedge whose face makes 155° with it, near enough); at half
    /// the height the shape is symmetric. Centred on its bounding box, like [`Solid::wedge`].
    pub fn two_faced(edge_height: f64, height: f64, width: f64, length: f64, side_area: f64) -> Result<Solid, crate::DemError> {
        let face_start = 2.0 * side_area / height - length;
        if !(0.0..=height / 2.0 + 1e-12).contains(&edge_height) || !(0.0..length).contains(&face_start) {
            return Err(crate::DemError::Shape(format!(
                "a two-faced head {:.0} mm long and {:.0} mm high with its edge {:.1} mm up cannot have a side area of {:.1} cm² \
                 (the edge between the base and half the height, the faces starting inside the length)",
                1e3 * length,
                1e3 * height,
                1e3 * edge_height,
                1e4 * side_area
            )));
        }
        let mut pts = vec![[0.0, 0.0]];
        if edge_height > 0.0 {
            pts.push([face_start, 0.0]);
        }
        pts.extend([[length, edge_height], [face_start, height], [0.0, height]]);
        let c = [length / 2.0, height / 2.0];
        let vertices = pts.iter().map(|p| [p[0] - c[0], p[1] - c[1]]).collect();
        Ok(Solid::Prism { section: Section::Polygon { vertices }, half_length: width / 2.0 })
    }

    /// The extent along x of a prism's section (m; 2 × the radius for a sphere).
    pub fn length_x(&self) -> f64 {
        match self {
            Solid::Sphere { radius } => 2.0 * radius,
            Solid::Prism { section: Section::Circle { radius }, .. } => 2.0 * radius,
            Solid::Prism { section: Section::Rect { half }, .. } => 2.0 * half[0],
            Solid::Prism { section: Section::Polygon { vertices }, .. } => {
                let (lo, hi) = vertices.iter().fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v[0]), b.max(v[0])));
                hi - lo
            }
        }
    }

    /// The nearest surface point's signed distance and outward normal, for a point `q` in the
    /// body frame.
    pub fn nearest(&self, q: V3) -> Nearest {
        match self {
            Solid::Sphere { radius } => {
                let r = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
                if r < 1e-300 {
                    return Nearest { distance: -radius, normal: [0.0, 0.0, 1.0] };
                }
                Nearest { distance: r - radius, normal: [q[0] / r, q[1] / r, q[2] / r] }
            }
            Solid::Prism { section, half_length } => {
                let (d2, n2) = section.nearest([q[0], q[2]]);
                let da = q[1].abs() - half_length;
                let sy = if q[1] < 0.0 { -1.0 } else { 1.0 };
                if d2 > 0.0 && da > 0.0 {
                    let d = (d2 * d2 + da * da).sqrt();
                    Nearest { distance: d, normal: [n2[0] * d2 / d, sy * da / d, n2[1] * d2 / d] }
                } else if d2 > da {
                    Nearest { distance: d2, normal: [n2[0], 0.0, n2[1]] }
                } else {
                    Nearest { distance: da, normal: [0.0, sy, 0.0] }
                }
            }
        }
    }

    /// Radius of the sphere about the centre that holds the shape.
    pub fn bound(&self) -> f64 {
        match self {
            Solid::Sphere { radius } => *radius,
            Solid::Prism { section, half_length } => (section.bound().powi(2) + half_length * half_length).sqrt(),
        }
    }

    /// Volume (m³).
    pub fn volume(&self) -> f64 {
        match self {
            Solid::Sphere { radius } => 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3),
            Solid::Prism { section, half_length } => section.moments().0 * 2.0 * half_length,
        }
    }

    /// Principal moments of inertia about the body axes for a uniform solid of `mass` (kg).
    /// For a polygon the section's centroid is taken at the origin (close for the wedges).
    pub fn inertia(&self, mass: f64) -> V3 {
        match self {
            Solid::Sphere { radius } => [0.4 * mass * radius * radius; 3],
            Solid::Prism { section, half_length } => {
                let (a, ixx, izz) = section.moments();
                let (mx, mz) = (ixx / a, izz / a);
                let my = half_length * half_length / 3.0;
                [mass * (my + mz), mass * (mx + mz), mass * (mx + my)]
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn cylinder_faces_edges_and_inside() {
        let c = Solid::cylinder(0.02, 0.04);
        // Beside the curved face.
        let n = c.nearest([0.015, 0.0, 0.0]);
        assert!(close(n.distance, 0.005) && close(n.normal[0], 1.0));
        // Beyond an end cap.
        let n = c.nearest([0.0, 0.025, 0.0]);
        assert!(close(n.distance, 0.005) && close(n.normal[1], 1.0));
        // Off the rim: the distance to the circular edge.
        let n = c.nearest([0.013, 0.024, 0.0]);
        assert!(close(n.distance, (0.003f64.powi(2) + 0.004f64.powi(2)).sqrt()), "{n:?}");
        // Inside, nearer the curved face than the caps.
        let n = c.nearest([0.0, 0.0, -0.008]);
        assert!(close(n.distance, -0.002) && close(n.normal[2], -1.0));
    }

    #[test]
    fn box_matches_its_rectangle() {
        let b = Solid::cuboid([0.02, 0.04, 0.01]);
        let n = b.nearest([0.012, 0.0, 0.007]);
        assert!(close(n.distance, (0.002f64.powi(2) + 0.002f64.powi(2)).sqrt()));
        let n = b.nearest([0.0, 0.0, 0.004]);
        assert!(close(n.distance, -0.001) && close(n.normal[2], 1.0));
        assert!(close(b.volume(), 0.02 * 0.04 * 0.01));
    }

    /// A polygon rectangle agrees with the rectangle section everywhere, outside and inside.
    #[test]
    fn polygon_agrees_with_rect() {
        let rect = Section::Rect { half: [0.01, 0.005] };
        let poly = Section::Polygon { vertices: vec![[-0.01, -0.005], [0.01, -0.005], [0.01, 0.005], [-0.01, 0.005]] };
        for i in -12..=12 {
            for j in -12..=12 {
                let p = [i as f64 * 0.0013 + 1.1e-5, j as f64 * 0.0007 + 3.7e-6];
                let (a, na) = rect.nearest(p);
                let (b, nb) = poly.nearest(p);
                assert!((a - b).abs() < 1e-12, "{p:?}: {a} vs {b}");
                if a.abs() > 1e-9 {
                    assert!((na[0] - nb[0]).abs() < 1e-9 && (na[1] - nb[1]).abs() < 1e-9, "{p:?}");
                }
            }
        }
        let (a, ixx, izz) = poly.moments();
        let (ra, rixx, rizz) = rect.moments();
        assert!(close(a, ra) && close(ixx, rixx) && close(izz, rizz));
    }

    /// A tapered block laid flat: as wide as the cuboid between its two widths at its middle,
    /// narrowing towards its front, its sides sloping; with a width of zero, a triangle.
    #[test]
    fn a_tapered_block_narrows_along_its_length() {
        use super::super::vec3::{apply, apply_t};
        let (b, r) = Solid::tapered_block(0.004, 0.016, 0.008, 0.01);
        let at = |p: V3| b.nearest(apply_t(&r, p));
        // Beside the middle, 1 mm out from the 6 mm half-width: the side runs from 8 mm at
        // the back to 4 mm at the front, so it lies 1/√2 mm away along a normal leaning forward.
        let side = at([0.0, 0.007, 0.0]);
        let n = apply(&r, side.normal);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!(close(side.distance, 0.001 * h) && close(n[0], h) && close(n[1], h) && n[2].abs() < 1e-12, "{side:?} {n:?}");
        // Above and below: the height's faces.
        assert!(close(at([0.0, 0.0, 0.006]).distance, 0.001) && close(apply(&r, at([0.0, 0.0, 0.006]).normal)[2], 1.0));
        assert!(close(b.volume(), 0.004 * 0.012 * 0.01));
        let (tip, _) = Solid::tapered_block(0.004, 0.008, 0.0, 0.01);
        assert!(close(tip.volume(), 0.004 * 0.004 * 0.01));
        // Past the point, the distance to the point's edge.
        assert!(close(tip.nearest(apply_t(&r, [0.003, 0.0, 0.0])).distance, 0.001));
    }

    #[test]
    fn two_faced_heads_keep_their_side_area_and_point_at_their_edge() {
        let (h, w, l, area) = (0.05, 0.055, 0.11, 0.05 * 0.06);
        for edge in [0.0, 0.0125, 0.025] {
            let s = Solid::two_faced(edge, h, w, l, area).unwrap();
            assert!((s.volume() - area * w).abs() < 1e-12, "edge {edge}: volume {}", s.volume());
            assert!((s.length_x() - l).abs() < 1e-12);
            // The leading edge: just ahead of it is outside, just behind it inside.
            let at = [l / 2.0, 0.0, edge - h / 2.0 + if edge == 0.0 { 1e-4 } else { 0.0 }];
            assert!(s.nearest([at[0] + 1e-4, 0.0, at[2]]).distance > 0.0 && s.nearest([at[0] - 1e-3, 0.0, at[2]]).distance < 0.0);
        }
        assert!(Solid::two_faced(0.03, h, w, l, area).is_err(), "an edge above half the height");
        assert!(Solid::two_faced(0.0, h, w, l, 0.01).is_err(), "a side area the length cannot hold");
    }

    #[test]
    fn wedges_keep_their_side_area_and_lean_the_right_way() {
        for alpha in [25.0f64, 60.0, 90.0, 120.0, 155.0] {
            let w = Solid::wedge(alpha.to_radians(), 0.05, 0.055, 0.06).unwrap();
            assert!((w.volume() - 0.05 * 0.06 * 0.055).abs() < 1e-12, "{alpha}");
            // The leading face's outward normal points up (α < 90°), level, or down (α > 90°).
            let Solid::Prism { section: Section::Polygon { vertices }, .. } = &w else { panic!() };
            let (a, b) = (vertices[1], vertices[2]);
            let up = -(b[0] - a[0]);
            assert!(
                if alpha < 89.0 {
                    up > 0.0
                } else if alpha > 91.0 {
                    up < 0.0
                } else {
                    up.abs() < 1e-12
                },
                "{alpha}: {up}"
            );
        }
        assert!(Solid::wedge(10f64.to_radians(), 0.05, 0.055, 0.06).is_err());
    }
}
