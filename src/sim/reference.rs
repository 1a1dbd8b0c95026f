//! Published data the solvers are checked against.

/// Martin & Moyce (1952) dam break, Z = x/a against T = t √(2g/a) (`docs/sph-reference.md`).
pub const MARTIN_MOYCE: [(f64, f64); 8] = [
    (0.832, 1.217),
    (1.219, 1.474),
    (1.997, 2.292),
    (2.547, 2.995),
    (3.345, 4.134),
    (4.034, 4.944),
    (4.418, 5.881),
    (5.091, 6.980),
];

/// Martin & Moyce's Z at `t`, linearly interpolated (extrapolated past the table's ends).
pub fn martin_moyce(t: f64) -> f64 {
    let w = MARTIN_MOYCE.windows(2).find(|w| t <= w[1].0).unwrap_or(&MARTIN_MOYCE[6..8]);
    let (a, b) = (w[0], w[1]);
    a.1 + (t - a.0) / (b.0 - a.0) * (b.1 - a.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_between_and_hits_the_table() {
        assert_eq!(martin_moyce(1.219), 1.474);
        assert!((martin_moyce(1.2) - 1.4614).abs() < 1e-3);
        assert!(martin_moyce(3.0) > martin_moyce(2.5));
    }
}
