//! The vibrating drum's operating point (docs/model.md section 5).

/// A drum operating point: frequency and nominal amplitude of the axle's motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrumPoint {
    /// Excitation frequency f_d, Hz.
    pub freq_hz: f64,
    /// Nominal amplitude A_d, m (eccentric moment / drum mass, docs/model.md section 5).
    pub amplitude: f64,
}

impl DrumPoint {
    /// An operating point given by eccentric moment `m_e e` (kg m) and drum mass (kg).
    pub fn from_eccentric_moment(freq_hz: f64, eccentric_moment: f64, drum_mass: f64) -> Self {
        Self { freq_hz, amplitude: eccentric_moment / drum_mass }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::assert_rel;

    #[test]
    fn drum_point_from_eccentric_moment() {
        // docs/model.md section 5: nominal amplitude = eccentric moment / drum mass. Hand
        // arithmetic: 7.6 kg m / 4000 kg = 1.9 mm exactly in decimals; one rounded
        // division, so 2 ulp (4.4e-16 relative).
        let d = DrumPoint::from_eccentric_moment(28.0, 7.6, 4000.0);
        assert_rel(d.amplitude, 1.9e-3, 2.0 * f64::EPSILON, "nominal amplitude");
        assert_rel(d.freq_hz, 28.0, 0.0, "frequency copied unchanged");
    }
}
