//! The visible part of a mesh: a sphere seen from one side keeps about its front half and
//! nothing facing away, a sphere behind another is mostly dropped, eight views round a model
//! see nearly all of it, and every part is a valid mesh with its attributes in step.

use std::collections::HashSet;

use mesh::field::FnField;
use mesh::mc::{polygonise, McOptions};
use mesh::topology::{check_finite, check_indices};
use mesh::visible::{visible_part, View, ViewError, DEFAULT_MARGIN};
use mesh::Mesh;

/// A coloured sphere of the given radius round `centre`, meshed by marching cubes.
fn sphere(centre: [f32; 3], radius: f32, resolution: usize) -> Mesh {
    let field =
        FnField::new(move |p: [f32; 3]| radius * radius - (0..3).map(|i| (p[i] - centre[i]).powi(2)).sum::<f32>())
            .with_color(|p: [f32; 3]| [0.5 + p[0].clamp(-0.5, 0.5), 0.5, 0.5]);
    let lo = centre.map(|c| f64::from(c - radius) - 0.25);
    let hi = centre.map(|c| f64::from(c + radius) + 0.25);
    polygonise(&field, &McOptions::new(lo, hi, resolution), &frep::Cancel::never()).unwrap()
}

/// Both meshes in one, the second's vertices after the first's.
fn join(a: &Mesh, b: &Mesh) -> Mesh {
    let offset = a.positions.len() as u32;
    let cat = |x: &[[f32; 3]], y: &[[f32; 3]]| x.iter().chain(y).copied().collect();
    Mesh {
        positions: cat(&a.positions, &b.positions),
        normals: cat(&a.normals, &b.normals),
        colors: cat(&a.colors, &b.colors),
        triangles: a.triangles.iter().copied().chain(b.triangles.iter().map(|t| t.map(|v| v + offset))).collect(),
    }
}

fn view_from(eye: [f64; 3]) -> View {
    View { eye, target: [0.0; 3], up: [0.0, 1.0, 0.0], fov_y: 50f64.to_radians(), aspect: 1.5 }
}

/// The part is a valid mesh: indices in range, no unused vertex, attributes in step.
fn assert_valid(whole: &Mesh, part: &Mesh) {
    check_indices(part).unwrap();
    check_finite(part).unwrap();
    assert_eq!(part.normals.len(), part.positions.len());
    assert_eq!(part.colors.len(), part.positions.len());
    assert_eq!(whole.has_normals(), part.has_normals());
    assert_eq!(whole.has_colors(), part.has_colors());
}

/// A triangle's corners, the identity that survives renumbering.
fn key(mesh: &Mesh, t: [u32; 3]) -> [[u32; 3]; 3] {
    let mut corners = t.map(|v| mesh.positions[v as usize].map(f32::to_bits));
    corners.sort();
    corners
}

fn centroid_and_normal(mesh: &Mesh, t: [u32; 3]) -> ([f64; 3], [f64; 3]) {
    let [a, b, c] = t.map(|v| mesh.positions[v as usize].map(f64::from));
    let u: [f64; 3] = std::array::from_fn(|i| b[i] - a[i]);
    let w: [f64; 3] = std::array::from_fn(|i| c[i] - a[i]);
    let n = [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]];
    (std::array::from_fn(|i| (a[i] + b[i] + c[i]) / 3.0), n)
}

#[test]
fn a_sphere_seen_from_one_side_keeps_its_front_half_and_nothing_facing_away() {
    let whole = sphere([0.0; 3], 1.0, 48);
    assert!(whole.triangle_count() > 5000, "{} triangles", whole.triangle_count());
    let eye = [0.0, 0.0, 6.0];
    let part = visible_part(&whole, &view_from(eye), DEFAULT_MARGIN).unwrap();
    assert_valid(&whole, &part);
    let share = part.triangle_count() as f64 / whole.triangle_count() as f64;
    assert!((0.35..0.65).contains(&share), "kept {share} of the triangles");
    for &t in &part.triangles {
        let (c, n) = centroid_and_normal(&part, t);
        let to_eye: [f64; 3] = std::array::from_fn(|i| eye[i] - c[i]);
        let cos = (0..3).map(|i| n[i] * to_eye[i]).sum::<f64>()
            / ((0..3).map(|i| n[i] * n[i]).sum::<f64>() * (0..3).map(|i| to_eye[i] * to_eye[i]).sum::<f64>()).sqrt();
        assert!(cos > -DEFAULT_MARGIN, "a kept triangle at {c:?} faces away (cosine {cos})");
        assert!(c[2] > -0.3, "a kept triangle at {c:?} is on the far side");
    }
    // Every triangle facing the eye squarely is kept: no holes in the middle of the view.
    let kept: HashSet<_> = part.triangles.iter().map(|&t| key(&part, t)).collect();
    let front = whole.triangles.iter().filter(|&&t| centroid_and_normal(&whole, t).0[2] > 0.5);
    for &t in front {
        assert!(
            kept.contains(&key(&whole, t)),
            "a front triangle at {:?} is missing",
            centroid_and_normal(&whole, t).0
        );
    }
}

#[test]
fn with_no_margin_the_part_is_smaller() {
    let whole = sphere([0.0; 3], 1.0, 40);
    let view = view_from([0.0, 0.0, 6.0]);
    let tight = visible_part(&whole, &view, 0.0).unwrap();
    let wide = visible_part(&whole, &view, 0.3).unwrap();
    assert!(tight.triangle_count() > 0);
    assert!(tight.triangle_count() < wide.triangle_count(), "{} vs {}", tight.triangle_count(), wide.triangle_count());
}

#[test]
fn a_sphere_behind_another_is_mostly_dropped() {
    let front = sphere([0.0, 0.0, 0.0], 1.0, 40);
    let back = sphere([0.0, 0.0, -4.0], 0.8, 40);
    let whole = join(&front, &back);
    let part = visible_part(&whole, &view_from([0.0, 0.0, 6.0]), DEFAULT_MARGIN).unwrap();
    assert_valid(&whole, &part);
    let back_kept = part.triangles.iter().filter(|&&t| centroid_and_normal(&part, t).0[2] < -2.0).count();
    let front_kept = part.triangle_count() - back_kept;
    assert!(front_kept as f64 > 0.35 * front.triangle_count() as f64, "{front_kept} of the front sphere kept");
    assert!(
        (back_kept as f64) < 0.05 * back.triangle_count() as f64,
        "{back_kept} of {} triangles of the hidden sphere kept",
        back.triangle_count()
    );
    // Seen from the other side, the roles swap.
    let other = visible_part(&whole, &view_from([0.0, 0.0, -10.0]), DEFAULT_MARGIN).unwrap();
    let back_seen = other.triangles.iter().filter(|&&t| centroid_and_normal(&other, t).0[2] < -2.0).count();
    assert!(back_seen as f64 > 0.3 * back.triangle_count() as f64, "{back_seen} of the near sphere seen");
}

#[test]
fn eight_views_round_a_model_see_nearly_all_of_it() {
    let whole = join(&sphere([-0.8, 0.0, 0.0], 1.0, 40), &sphere([1.2, 0.3, 0.2], 0.7, 40));
    let mut seen = HashSet::new();
    for k in 0..8 {
        let angle = f64::from(k) * std::f64::consts::TAU / 8.0;
        // Round the model and alternately above and below it, so the poles are seen too.
        let height = if k % 2 == 0 { 3.0 } else { -3.0 };
        let view = view_from([7.0 * angle.cos(), height, 7.0 * angle.sin()]);
        let part = visible_part(&whole, &view, DEFAULT_MARGIN).unwrap();
        assert_valid(&whole, &part);
        assert!(part.triangle_count() < whole.triangle_count() * 7 / 10, "view {k} holds {}", part.triangle_count());
        seen.extend(part.triangles.iter().map(|&t| key(&part, t)));
    }
    let all: HashSet<_> = whole.triangles.iter().map(|&t| key(&whole, t)).collect();
    let covered = seen.intersection(&all).count() as f64 / all.len() as f64;
    assert!(covered > 0.97, "the eight views saw {covered} of the triangles");
}

#[test]
fn the_frustum_cuts_off_what_is_beside_the_view() {
    let whole = sphere([0.0; 3], 1.0, 40);
    // Looking past the sphere, well to its side.
    let view = View { target: [8.0, 0.0, 0.0], ..view_from([0.0, 0.0, 6.0]) };
    assert_eq!(visible_part(&whole, &view, DEFAULT_MARGIN).unwrap().triangle_count(), 0);
    // Close up, only the patch in front of the eye.
    let close = View { fov_y: 20f64.to_radians(), ..view_from([0.0, 0.0, 1.5]) };
    let part = visible_part(&whole, &close, DEFAULT_MARGIN).unwrap();
    assert_valid(&whole, &part);
    assert!(part.triangle_count() > 0);
    assert!(part.triangle_count() < whole.triangle_count() / 10, "{} kept", part.triangle_count());
}

#[test]
fn an_empty_mesh_has_an_empty_part_and_bad_views_are_refused() {
    let view = view_from([0.0, 0.0, 6.0]);
    assert_eq!(visible_part(&Mesh::default(), &view, DEFAULT_MARGIN).unwrap(), Mesh::default());
    let whole = sphere([0.0; 3], 1.0, 10);
    let refused = |v: View, margin: f64| visible_part(&whole, &v, margin).unwrap_err();
    assert_eq!(refused(View { target: view.eye, ..view }, 0.1), ViewError::EyeAtTarget);
    assert_eq!(refused(View { up: [0.0, 0.0, 2.0], ..view }, 0.1), ViewError::UpAlongView);
    assert_eq!(refused(View { fov_y: 4.0, ..view }, 0.1), ViewError::FieldOfView(4.0));
    assert_eq!(refused(View { aspect: 0.0, ..view }, 0.1), ViewError::Aspect(0.0));
    assert_eq!(refused(View { eye: [f64::NAN, 0.0, 0.0], ..view }, 0.1), ViewError::NotFinite("eye"));
    assert_eq!(refused(view, -0.5), ViewError::Margin(-0.5));
    assert!(refused(view, 2.0).to_string().contains("margin 2"));
}
