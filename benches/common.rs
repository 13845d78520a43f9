//! What the criterion benches share: the smooth asymmetric target they all servo on.

/// `n` points of a smooth asymmetric outline (metres, plane z = 0) of mean radius
/// 8 cm, sampled uniformly in angle from `phase` (radians) on: another `phase` is
/// another sampling of the same outline.
pub fn target(n: usize, phase: f64) -> Vec<[f64; 3]> {
    (0..n)
        .map(|i| {
            let t = phase + std::f64::consts::TAU * i as f64 / n as f64;
            let r = 0.08
                * (1.0 + 0.2 * (2.0 * t).cos() + 0.1 * (3.0 * t).sin() + 0.05 * (5.0 * t).cos());
            [r * t.cos(), r * t.sin(), 0.0]
        })
        .collect()
}
