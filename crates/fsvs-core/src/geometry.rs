//! Rigid-body geometry: SO(3)/SE(3) exponential and logarithm, pose vectors,
//! projection of object points, rotation warps (infinite homography) and
//! plane homographies.
//!
//! Conventions: `cMo` is the 4×4 pose of the object in the camera frame
//! (`P_c = cRo·P_o + cto`); rotation vectors are θu (axis × angle, radians
//! unless a name says degrees); twists are `(v, ω)`: linear then angular.

use nalgebra::{Matrix3, Matrix4, Vector3};
use thiserror::Error;

use crate::Point2;

/// Largest rotation-vector norm accepted (radians): beyond it θ mod 2π has no
/// significant digits left.
pub const MAX_ANGLE: f64 = 1e6;

/// Tolerance on orthonormality of a rotation (‖RᵀR − I‖∞) and on the last row of a pose.
pub const ROTATION_TOLERANCE: f64 = 1e-6;

/// Errors of the geometry functions.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum GeometryError {
    /// A buffer sized by the input could not be allocated (Python's `MemoryError`).
    #[error(transparent)]
    Memory(#[from] crate::memory::AllocError),
    /// A value is NaN or infinite.
    #[error("{name} contains a non-finite value; every entry must be a finite number")]
    NonFinite {
        /// Argument name.
        name: &'static str,
    },
    /// A matrix is not a rotation (orthonormal with determinant +1).
    #[error("{name} is not a rotation matrix (|RᵀR − I| = {error:.2e}, det = {det:.6}); expected an orthonormal 3×3 matrix with det +1")]
    NotRotation {
        /// Argument name.
        name: &'static str,
        /// Orthonormality error.
        error: f64,
        /// Determinant.
        det: f64,
    },
    /// A 4×4 matrix whose last row is not `[0, 0, 0, 1]`.
    #[error("{name} is not a homogeneous transform: its last row must be [0, 0, 0, 1]")]
    NotHomogeneous {
        /// Argument name.
        name: &'static str,
    },
    /// A point lies in the camera plane `Z = 0` (or would be warped there).
    #[error("{name}: point {index} has depth Z = {depth:e}; it cannot be projected (points must not lie in the camera plane)")]
    ZeroDepth {
        /// Argument name.
        name: &'static str,
        /// Index of the point.
        index: usize,
        /// Its depth.
        depth: f64,
    },
    /// A rotation vector too large to mean anything.
    #[error(
        "{name}: the rotation angle {value:e} rad is too large; expected |theta| <= {max:e} rad"
    )]
    AngleTooLarge {
        /// Argument name.
        name: &'static str,
        /// The angle.
        value: f64,
        /// The bound.
        max: f64,
    },
    /// Too few or degenerate correspondences for a homography.
    #[error("homography: {0}")]
    Homography(String),
    /// A plane `nᵀP = d` that cannot be used (zero or non-finite normal, distance
    /// not positive and finite, or a camera in the plane).
    #[error("{name}: {reason}")]
    Plane {
        /// Argument name.
        name: &'static str,
        /// What is wrong.
        reason: &'static str,
    },
    /// Arrays whose lengths must agree.
    #[error("{name} has {got} entries, expected {expected}")]
    Length {
        /// Argument name.
        name: &'static str,
        /// Length given.
        got: usize,
        /// Length expected.
        expected: usize,
    },
}

/// Skew-symmetric matrix `[w]×` with `[w]× a = w × a`.
pub fn skew(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// Rotation from θu (radians) by Rodrigues' formula:
/// `R = I + sinθ/θ·[θu]× + (1 − cosθ)/θ²·[θu]×²`.
pub fn so3_exp(theta_u: &Vector3<f64>) -> Matrix3<f64> {
    let theta = theta_u.norm();
    let w = skew(theta_u);
    let w2 = w * w;
    let (a, b) = if theta < 1e-6 {
        let t2 = theta * theta;
        (1.0 - t2 / 6.0, 0.5 - t2 / 24.0)
    } else {
        (theta.sin() / theta, (1.0 - theta.cos()) / (theta * theta))
    };
    Matrix3::identity() + w * a + w2 * b
}

/// θu (radians, `θ ∈ [0, π]`) of a rotation matrix; accurate near 0 and near π.
pub fn so3_log(r: &Matrix3<f64>) -> Vector3<f64> {
    let cos = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let vee = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    // θ = atan2(sinθ, cosθ) with sinθ = ‖vee‖/2: accurate to rounding at every angle,
    // where acos(cosθ) loses half the digits near 0 and π (2e-8 rad at θ = π).
    let theta = (0.5 * vee.norm()).atan2(cos);
    if theta < 1e-6 {
        return vee * 0.5;
    }
    if theta < std::f64::consts::PI - 1e-3 {
        return vee * (theta / (2.0 * theta.sin()));
    }
    // Near π: u uᵀ = (S − cosθ I)/(1 − cosθ) with S the symmetric part of R.
    let s = (r + r.transpose()) * 0.5;
    let b = (s - Matrix3::identity() * cos) / (1.0 - cos);
    let i = (0..3)
        .max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)]))
        .unwrap_or(0);
    let mut u: Vector3<f64> = b.column(i).into_owned();
    let norm = u.norm();
    if norm > 0.0 {
        u /= norm;
    }
    if u.dot(&vee) < 0.0 {
        u = -u;
    }
    u * theta
}

/// Left Jacobian of SO(3): `exp(θ + dθ) ≈ exp([J_l(θ)·dθ]×)·exp(θ)`,
/// `J_l = I + (1 − cosθ)/θ²·[θ]× + (θ − sinθ)/θ³·[θ]×²` (also the `V` of [`se3_exp`]).
pub fn left_jacobian(w: &Vector3<f64>) -> Matrix3<f64> {
    v_matrix(w)
}

fn v_matrix(w: &Vector3<f64>) -> Matrix3<f64> {
    let theta = w.norm();
    let k = skew(w);
    let (a, b) = if theta < 1e-5 {
        let t2 = theta * theta;
        (0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0)
    } else {
        (
            (1.0 - theta.cos()) / (theta * theta),
            (theta - theta.sin()) / (theta * theta * theta),
        )
    };
    Matrix3::identity() + k * a + k * k * b
}

/// SE(3) exponential of a twist `(v, ω)` (m, rad):
/// `exp = [[R, V·v], [0, 1]]`, `R = exp([ω]×)`,
/// `V = I + (1 − cosθ)/θ²·[ω]× + (θ − sinθ)/θ³·[ω]×²`.
pub fn se3_exp(twist: &[f64; 6]) -> Matrix4<f64> {
    let v = Vector3::new(twist[0], twist[1], twist[2]);
    let w = Vector3::new(twist[3], twist[4], twist[5]);
    let r = so3_exp(&w);
    let t = v_matrix(&w) * v;
    compose(&r, &t)
}

/// SE(3) logarithm: the twist `(v, ω)` with `se3_exp(v, ω) = T` (θ ≤ π).
pub fn se3_log(t: &Matrix4<f64>) -> [f64; 6] {
    let (r, p) = split(t);
    let w = so3_log(&r);
    let v = v_matrix(&w).try_inverse().map(|vi| vi * p).unwrap_or(p);
    [v.x, v.y, v.z, w.x, w.y, w.z]
}

/// `[[R, t], [0, 1]]`.
pub fn compose(r: &Matrix3<f64>, t: &Vector3<f64>) -> Matrix4<f64> {
    let mut m = Matrix4::identity();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(r);
    m.fixed_view_mut::<3, 1>(0, 3).copy_from(t);
    m
}

/// Rotation and translation blocks of a homogeneous transform.
pub fn split(m: &Matrix4<f64>) -> (Matrix3<f64>, Vector3<f64>) {
    (
        m.fixed_view::<3, 3>(0, 0).into_owned(),
        m.fixed_view::<3, 1>(0, 3).into_owned(),
    )
}

/// Inverse of a rigid transform: `[[Rᵀ, −Rᵀt], [0, 1]]`.
pub fn inverse_rigid(m: &Matrix4<f64>) -> Matrix4<f64> {
    let (r, t) = split(m);
    let rt = r.transpose();
    compose(&rt, &(-(rt * t)))
}

/// Iteration cap of nalgebra's SVD (`SVD::new` has none and loops forever on a
/// matrix with non-finite entries, found by fuzzing); small matrices converge in
/// a few dozen.
pub(crate) const SVD_MAX_ITERATIONS: usize = 10_000;

/// Checks that a rotation vector (radians) is finite and at most [`MAX_ANGLE`].
pub fn check_rotation_vector(w: &Vector3<f64>, name: &'static str) -> Result<(), GeometryError> {
    if w.iter().any(|v| !v.is_finite()) {
        return Err(GeometryError::NonFinite { name });
    }
    // ‖w‖ by scaling with the largest entry: a finite but huge vector (1e200)
    // must report its angle, not an overflowed `inf`.
    let big = w.amax();
    let value = if big > 0.0 {
        big * (w / big).norm()
    } else {
        0.0
    };
    if !(value <= MAX_ANGLE) {
        return Err(GeometryError::AngleTooLarge {
            name,
            value,
            max: MAX_ANGLE,
        });
    }
    Ok(())
}

/// Checks that `r` is finite, orthonormal to [`ROTATION_TOLERANCE`] and has det +1.
pub fn check_rotation(r: &Matrix3<f64>, name: &'static str) -> Result<(), GeometryError> {
    if r.iter().any(|v| !v.is_finite()) {
        return Err(GeometryError::NonFinite { name });
    }
    let error = (r.transpose() * r - Matrix3::identity()).amax();
    let det = r.determinant();
    if error > ROTATION_TOLERANCE || (det - 1.0).abs() > ROTATION_TOLERANCE {
        return Err(GeometryError::NotRotation { name, error, det });
    }
    Ok(())
}

/// Checks a rigid homogeneous transform (finite, last row `[0,0,0,1]`, rotation block).
pub fn check_pose(m: &Matrix4<f64>, name: &'static str) -> Result<(), GeometryError> {
    if m.iter().any(|v| !v.is_finite()) {
        return Err(GeometryError::NonFinite { name });
    }
    let last = [m[(3, 0)], m[(3, 1)], m[(3, 2)], m[(3, 3)] - 1.0];
    if last.iter().any(|v| v.abs() > ROTATION_TOLERANCE) {
        return Err(GeometryError::NotHomogeneous { name });
    }
    check_rotation(&split(m).0, name)
}

/// A pose vector `[tx, ty, tz, θux, θuy, θuz]` (metres, **degrees**) as `[[R(θu), t], [0, 1]]`
/// (ViSP's `vpPoseVector` with angles in degrees; the translation is taken as is).
pub fn pose_to_matrix(pose: &[f64; 6]) -> Result<Matrix4<f64>, GeometryError> {
    if pose.iter().any(|v| !v.is_finite()) {
        return Err(GeometryError::NonFinite { name: "pose" });
    }
    let w = Vector3::new(pose[3], pose[4], pose[5]) * std::f64::consts::PI / 180.0;
    check_rotation_vector(&w, "pose")?;
    Ok(compose(
        &so3_exp(&w),
        &Vector3::new(pose[0], pose[1], pose[2]),
    ))
}

/// The inverse of [`pose_to_matrix`]: `[t, θu in degrees]`.
pub fn matrix_to_pose(m: &Matrix4<f64>) -> Result<[f64; 6], GeometryError> {
    check_pose(m, "matrix")?;
    let (r, t) = split(m);
    let w = so3_log(&r) * 180.0 / std::f64::consts::PI;
    Ok([t.x, t.y, t.z, w.x, w.y, w.z])
}

/// Projects object points: `P_c = cRo·P_o + cto`, `x = X_c/Z_c`, `y = Y_c/Z_c`.
///
/// Returns the normalized points `(N, 2)` and the depths `Z_c` `(N,)` (metres).
/// Points behind the camera (`Z_c < 0`) are projected as the formula says; the
/// caller checks the depths. Errors if a point has `|Z_c| < 1e-12` (no projection).
pub fn project_points(
    c_m_o: &Matrix4<f64>,
    points: &[[f64; 3]],
) -> Result<(Vec<Point2>, Vec<f64>), GeometryError> {
    check_pose(c_m_o, "cMo")?;
    if points.iter().flatten().any(|v| !v.is_finite()) {
        return Err(GeometryError::NonFinite { name: "points" });
    }
    let (r, t) = split(c_m_o);
    let mut xy = crate::memory::try_with_capacity(points.len(), "points")?;
    let mut z = crate::memory::try_with_capacity(points.len(), "points")?;
    for (index, p) in points.iter().enumerate() {
        let pc = r * Vector3::new(p[0], p[1], p[2]) + t;
        if pc.z.abs() < 1e-12 {
            return Err(GeometryError::ZeroDepth {
                name: "points",
                index,
                depth: pc.z,
            });
        }
        xy.push([pc.x / pc.z, pc.y / pc.z]);
        z.push(pc.z);
    }
    Ok((xy, z))
}

/// Warps normalized points by a camera rotation (infinite homography):
/// `x' = π(R·[x, y, 1]ᵀ)`, with `π([X, Y, Z]) = [X/Z, Y/Z]`.
///
/// If `P_d = R·P_c` for every point (pure rotation between the views), this maps
/// the current view to the desired one. Errors if a warped point gets `Z ≤ 1e-12`.
pub fn warp_rotation(points: &[Point2], r: &Matrix3<f64>) -> Result<Vec<Point2>, GeometryError> {
    if points.iter().flatten().any(|v| !v.is_finite()) {
        return Err(GeometryError::NonFinite { name: "points" });
    }
    check_rotation(r, "rotation")?;
    let mut out = crate::memory::try_vec(points.len(), [0.0; 2], "points")?;
    warp_rotation_into(points, r, &mut out)?;
    Ok(out)
}

/// [`warp_rotation`] into a caller buffer of the same length.
pub fn warp_rotation_into(
    points: &[Point2],
    r: &Matrix3<f64>,
    out: &mut [Point2],
) -> Result<(), GeometryError> {
    for (index, (p, o)) in points.iter().zip(out.iter_mut()).enumerate() {
        let x = r[(0, 0)] * p[0] + r[(0, 1)] * p[1] + r[(0, 2)];
        let y = r[(1, 0)] * p[0] + r[(1, 1)] * p[1] + r[(1, 2)];
        let z = r[(2, 0)] * p[0] + r[(2, 1)] * p[1] + r[(2, 2)];
        if !(z > 1e-12) {
            return Err(GeometryError::ZeroDepth {
                name: "points",
                index,
                depth: z,
            });
        }
        *o = [x / z, y / z];
    }
    Ok(())
}

/// Hartley's normalization of a point set: the centroid to the origin, the mean
/// distance to it √2. `T = [[s, 0, −s·m_x], [0, s, −s·m_y], [0, 0, 1]]`.
pub(crate) fn normalization(points: &[Point2]) -> Matrix3<f64> {
    let m = crate::contour::mean(points);
    let dist = |f: fn(f64, f64) -> f64| {
        points
            .iter()
            .map(|p| f(p[0] - m[0], p[1] - m[1]))
            .sum::<f64>()
            / points.len().max(1) as f64
    };
    // `hypot` (costly) only where the squares overflow (coordinates beyond ~1e150)
    let mut mean_dist = dist(|x, y| (x * x + y * y).sqrt());
    if !mean_dist.is_finite() {
        mean_dist = dist(f64::hypot);
    }
    let s = if mean_dist > 0.0 {
        std::f64::consts::SQRT_2 / mean_dist
    } else {
        1.0
    };
    Matrix3::new(s, 0.0, -s * m[0], 0.0, s, -s * m[1], 0.0, 0.0, 1.0)
}

fn check_not_collinear(pts: &[Point2], name: &'static str) -> Result<(), GeometryError> {
    // the 2×2 scatter of the points about their mean: a (near) zero smallest
    // eigenvalue relative to the largest means collinear points, whose homography
    // (if the DLT finds one) is singular and has no pose
    let n = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p[0] / n, b + p[1] / n));
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for p in pts {
        let (dx, dy) = (p[0] - mx, p[1] - my);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    let tr = sxx + syy;
    let det = sxx * syy - sxy * sxy;
    // λ_min·λ_max = det, λ_max ≤ tr: λ_min/λ_max ≥ det/tr²
    if tr.is_finite() && !(det > 1e-20 * tr * tr) {
        return Err(GeometryError::Homography(format!(
            "{name}: the correspondences are degenerate: the points are collinear (or coincide), no homography between the views"
        )));
    }
    Ok(())
}

/// Homography between corresponding points by the normalized DLT (Hartley):
/// `[x_c, y_c, 1]ᵀ ∝ H·[x_d, y_d, 1]ᵀ`, `H` scaled to `‖H‖_F = 1` with `H₃₃ ≥ 0`.
pub fn estimate_homography(
    current: &[Point2],
    desired: &[Point2],
) -> Result<Matrix3<f64>, GeometryError> {
    if current.len() != desired.len() {
        return Err(GeometryError::Length {
            name: "current",
            got: current.len(),
            expected: desired.len(),
        });
    }
    let n = current.len();
    if n < 4 {
        return Err(GeometryError::Homography(format!(
            "needs at least 4 correspondences, got {n}"
        )));
    }
    for (name, pts) in [("current", current), ("desired", desired)] {
        if pts.iter().flatten().any(|v| !v.is_finite()) {
            return Err(GeometryError::NonFinite { name });
        }
    }
    for (name, pts) in [("current", current), ("desired", desired)] {
        check_not_collinear(pts, name)?;
    }
    let tc = normalization(current);
    let td = normalization(desired);
    // Accumulate the 9×9 normal matrix AᵀA of the DLT rows directly (no 2N×9 matrix).
    let mut ata = nalgebra::SMatrix::<f64, 9, 9>::zeros();
    for i in 0..n {
        let c = tc * Vector3::new(current[i][0], current[i][1], 1.0);
        let d = td * Vector3::new(desired[i][0], desired[i][1], 1.0);
        let (u, v) = (c.x / c.z, c.y / c.z);
        let (x, y) = (d.x / d.z, d.y / d.z);
        let r0 = [-x, -y, -1.0, 0.0, 0.0, 0.0, u * x, u * y, u];
        let r1 = [0.0, 0.0, 0.0, -x, -y, -1.0, v * x, v * y, v];
        for r in [r0, r1] {
            for j in 0..9 {
                for k in j..9 {
                    ata[(j, k)] += r[j] * r[k];
                }
            }
        }
    }
    for j in 0..9 {
        for k in 0..j {
            ata[(j, k)] = ata[(k, j)];
        }
    }
    // Smallest right singular vector of A via the 9×9 normal matrix (A is well scaled
    // after Hartley normalization). Coordinates near f64::MAX overflow the
    // normalization (found by fuzzing: the SVD then never converged).
    if ata.iter().any(|v| !v.is_finite()) {
        return Err(GeometryError::Homography(
            "the normalized DLT system is not finite (coordinates too large)".into(),
        ));
    }
    let svd = nalgebra::SVD::try_new(ata, false, true, f64::EPSILON, SVD_MAX_ITERATIONS)
        .ok_or_else(|| GeometryError::Homography("the SVD did not converge".into()))?;
    let vt = svd
        .v_t
        .ok_or_else(|| GeometryError::Homography("SVD failed".into()))?;
    let (imin, smin) =
        svd.singular_values
            .iter()
            .enumerate()
            .fold(
                (0, f64::MAX),
                |(bi, bv), (i, &v)| if v < bv { (i, v) } else { (bi, bv) },
            );
    let smax = svd.singular_values.max();
    let second = svd
        .singular_values
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != imin)
        .fold(f64::MAX, |acc, (_, &v)| acc.min(v));
    if !(second > 1e-12 * smax) || !smin.is_finite() {
        return Err(GeometryError::Homography(
            "the correspondences are degenerate (collinear points?)".into(),
        ));
    }
    let h = vt.row(imin);
    let hn = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
    let tci = tc
        .try_inverse()
        .ok_or_else(|| GeometryError::Homography("degenerate normalization".into()))?;
    let mut hm = tci * hn * td;
    let norm = hm.norm();
    if !(norm > 0.0 && norm.is_finite()) {
        return Err(GeometryError::Homography("null homography".into()));
    }
    hm /= norm;
    if hm[(2, 2)] < 0.0 {
        hm = -hm;
    }
    Ok(hm)
}

/// Checks a plane `nᵀP = d`: a finite non-zero `normal` and a positive finite
/// `distance` (the errors name `normal_name` and `distance_name`). Returns the unit normal.
pub fn check_plane(
    normal: &Vector3<f64>,
    distance: f64,
    normal_name: &'static str,
    distance_name: &'static str,
) -> Result<Vector3<f64>, GeometryError> {
    let nn = normal.norm();
    if !(nn > 0.0 && nn.is_finite()) {
        return Err(GeometryError::Plane {
            name: normal_name,
            reason: "the plane normal must be a finite non-zero vector",
        });
    }
    if !(distance > 0.0 && distance.is_finite()) {
        return Err(GeometryError::Plane {
            name: distance_name,
            reason: "the plane distance must be a positive finite number (metres)",
        });
    }
    Ok(normal / nn)
}

/// The pose of the current camera in the desired frame, `cdMc = inv([cRd, ctd])`,
/// from the homography `current ∝ H·desired` decomposed with the target plane
/// `nᵀP = d` of the desired frame ([`decompose_homography`]).
pub fn homography_pose(
    h: &Matrix3<f64>,
    normal: &Vector3<f64>,
    distance: f64,
) -> Result<Matrix4<f64>, GeometryError> {
    let (c_r_d, c_t_d) = decompose_homography(h, normal, distance)?;
    Ok(inverse_rigid(&compose(&c_r_d, &c_t_d)))
}

/// Decomposes a plane homography with the plane known in the desired frame.
///
/// With `nᵀP_d = d` the plane (unit normal `n`, distance `d > 0` metres) and
/// `P_c = cRd·P_d + ctd`, the homography is `H ∝ cRd + ctd·nᵀ/d`. For `u ⊥ n`,
/// `H·u = λ·cRd·u`, which gives `λ` and `cRd` (orthonormalized); then
/// `ctd = d·(H/λ − cRd)·n`. The sign of `λ` puts the plane in front of the camera.
/// Returns `(cRd, ctd)`.
pub fn decompose_homography(
    h: &Matrix3<f64>,
    normal: &Vector3<f64>,
    distance: f64,
) -> Result<(Matrix3<f64>, Vector3<f64>), GeometryError> {
    if h.iter().any(|v| !v.is_finite()) {
        return Err(GeometryError::NonFinite { name: "homography" });
    }
    let n = check_plane(normal, distance, "normal", "distance")?;
    // Orthonormal u1, u2 with u1 × u2 = n.
    let helper = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u1 = (helper - n * n.dot(&helper)).normalize();
    let u2 = n.cross(&u1);
    let (h1, h2) = (h * u1, h * u2);
    let lambda = 0.5 * (h1.norm() + h2.norm());
    if !(lambda > 0.0) {
        return Err(GeometryError::Homography(
            "rank-deficient homography".into(),
        ));
    }
    // Sign: the point d·n of the plane must be in front of the camera: (H·n)_z/λ > 0.
    let sign = if (h * n).z >= 0.0 { 1.0 } else { -1.0 };
    let l = sign * lambda;
    let r1 = h1 / l;
    let r2 = h2 / l;
    let r3 = r1.cross(&r2);
    let basis = Matrix3::from_columns(&[u1, u2, n]);
    let approx = Matrix3::from_columns(&[r1, r2, r3]) * basis.transpose();
    let r = nearest_rotation(&approx)?;
    let t = (h / l - r) * n * distance;
    if t.iter().any(|v| !v.is_finite()) {
        // found by fuzzing: a nearly rank-2 H (λ ~ 1e-153) times a distance of 1e300
        return Err(GeometryError::Homography(
            "the translation overflows (plane distance too large for this homography)".into(),
        ));
    }
    Ok((r, t))
}

/// The rotation nearest to `m` in the Frobenius norm (polar factor by SVD, det +1).
pub fn nearest_rotation(m: &Matrix3<f64>) -> Result<Matrix3<f64>, GeometryError> {
    if m.iter().any(|v| !v.is_finite()) {
        return Err(GeometryError::NonFinite { name: "matrix" });
    }
    let svd = nalgebra::SVD::try_new(*m, true, true, f64::EPSILON, SVD_MAX_ITERATIONS)
        .ok_or_else(|| GeometryError::Homography("the SVD did not converge".into()))?;
    let (u, vt) = match (svd.u, svd.v_t) {
        (Some(u), Some(vt)) => (u, vt),
        _ => return Err(GeometryError::Homography("SVD failed".into())),
    };
    let mut d = Matrix3::identity();
    if (u * vt).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    Ok(u * d * vt)
}

impl GeometryError {
    /// The argument the error is about (`cdMc`, `points`, ...; `None` for a
    /// homography that cannot be formed).
    pub fn parameter(&self) -> Option<&'static str> {
        match self {
            Self::Memory(e) => e.parameter(),
            Self::NonFinite { name }
            | Self::NotRotation { name, .. }
            | Self::NotHomogeneous { name }
            | Self::ZeroDepth { name, .. }
            | Self::AngleTooLarge { name, .. }
            | Self::Plane { name, .. }
            | Self::Length { name, .. } => Some(name),
            Self::Homography(_) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn expm_series(m: &Matrix4<f64>) -> Matrix4<f64> {
        let mut out = Matrix4::identity();
        let mut term = Matrix4::identity();
        for k in 1..40 {
            term = term * m / k as f64;
            out += term;
        }
        out
    }

    proptest! {
        #[test]
        fn se3_exp_matches_series(v in proptest::array::uniform6(-2.0f64..2.0)) {
            let mut xi = Matrix4::zeros();
            let w = Vector3::new(v[3], v[4], v[5]);
            xi.fixed_view_mut::<3, 3>(0, 0).copy_from(&skew(&w));
            xi[(0, 3)] = v[0];
            xi[(1, 3)] = v[1];
            xi[(2, 3)] = v[2];
            let a = se3_exp(&v);
            let b = expm_series(&xi);
            prop_assert!((a - b).amax() < 1e-9);
        }

        #[test]
        fn se3_log_round_trip(v in proptest::array::uniform6(-1.5f64..1.5)) {
            let t = se3_exp(&v);
            let back = se3_log(&t);
            for i in 0..6 {
                prop_assert!((back[i] - v[i]).abs() < 1e-8, "{:?} vs {:?}", back, v);
            }
        }

        #[test]
        fn so3_log_near_pi(axis in proptest::array::uniform3(-1.0f64..1.0), eps in 0.0f64..1e-3) {
            let a = Vector3::from(axis);
            prop_assume!(a.norm() > 0.1);
            let w = a.normalize() * (std::f64::consts::PI - eps);
            let back = so3_log(&so3_exp(&w));
            let same = (back - w).norm() < 1e-7 || (eps < 1e-9 && (back + w).norm() < 1e-7);
            prop_assert!(same, "{:?} vs {:?}", back, w);
        }

        #[test]
        fn homography_decomposition_recovers_pose(
            w in proptest::array::uniform3(-0.5f64..0.5),
            t in proptest::array::uniform3(-0.3f64..0.3),
            tilt in proptest::array::uniform2(-0.4f64..0.4),
        ) {
            // Plane in the desired frame with normal n and distance d.
            let n = so3_exp(&Vector3::new(tilt[0], tilt[1], 0.0)) * Vector3::z();
            let d = 1.0;
            let r = so3_exp(&Vector3::from(w));
            let tt = Vector3::from(t);
            let mut desired = Vec::new();
            let mut current = Vec::new();
            let (e1, e2) = {
                let h = Vector3::x();
                let e1 = (h - n * n.dot(&h)).normalize();
                (e1, n.cross(&e1))
            };
            for i in 0..40 {
                let a = std::f64::consts::TAU * i as f64 / 40.0;
                let p = n * d + e1 * (0.2 * a.cos()) + e2 * (0.1 * a.sin() + 0.03 * (3.0 * a).cos());
                let pc = r * p + tt;
                prop_assume!(p.z > 0.1 && pc.z > 0.1);
                desired.push([p.x / p.z, p.y / p.z]);
                current.push([pc.x / pc.z, pc.y / pc.z]);
            }
            let h = estimate_homography(&current, &desired).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let (rr, te) = decompose_homography(&h, &n, d).map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert!((rr - r).amax() < 1e-7);
            prop_assert!((te - tt).amax() < 1e-7);
        }
    }

    #[test]
    fn pose_round_trip() -> Result<(), GeometryError> {
        let p = [0.1, -0.2, 1.5, -20.0, 30.0, 45.0];
        let back = matrix_to_pose(&pose_to_matrix(&p)?)?;
        for i in 0..6 {
            assert!((back[i] - p[i]).abs() < 1e-9);
        }
        let bad = Matrix4::from_element(1.0);
        assert!(matrix_to_pose(&bad).is_err());
        Ok(())
    }

    #[test]
    fn warp_is_projection_of_rotation() -> Result<(), GeometryError> {
        let r = so3_exp(&Vector3::new(0.2, -0.1, 0.3));
        let pts = vec![[0.1, 0.2], [-0.3, 0.05]];
        let w = warp_rotation(&pts, &r)?;
        for (p, q) in pts.iter().zip(&w) {
            let v = r * Vector3::new(p[0], p[1], 1.0);
            assert!((q[0] - v.x / v.z).abs() < 1e-15 && (q[1] - v.y / v.z).abs() < 1e-15);
        }
        Ok(())
    }
}
