//! The counts of the sweep's fallbacks to safer computations.

/// How often the sweep's route fell back to a slower, safer computation for one
/// configuration (all zero for the reference route).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Fallbacks {
    /// Frequencies at which the batched kernel's `L D L^T` failed its pivot test and
    /// the pivoted LU solved the system again.
    pub pivoted_lanes: u64,
    /// Spectra the Rayleigh functional iteration could not vouch for, computed by
    /// Francis QR instead.
    pub qr_spectra: u64,
    /// Spectra Francis QR could not give either (or whose shapes it could not
    /// find), computed by faer.
    pub faer_spectra: u64,
    /// Peak refinements stopped at the iteration limit before their tolerance (the
    /// best point so far is reported).
    pub unconverged_refinements: u64,
    /// A day's integrals stopped at the panel limit before their tolerance (the sums
    /// so far are reported).
    pub unconverged_integrals: u64,
    /// Days with a closed form ([`crate::residues`]) whose sums would have lost more
    /// than [`crate::residues::CLOSED_FORM_TOL`] (or whose poles could not be vouched
    /// for), integrated by quadrature instead.
    pub quadrature_days: u64,
}

impl std::ops::AddAssign for Fallbacks {
    /// Counts summed field by field (over the configurations of a part).
    fn add_assign(&mut self, other: Self) {
        let Self {
            pivoted_lanes,
            qr_spectra,
            faer_spectra,
            unconverged_refinements,
            unconverged_integrals,
            quadrature_days,
        } = other;
        self.pivoted_lanes += pivoted_lanes;
        self.qr_spectra += qr_spectra;
        self.faer_spectra += faer_spectra;
        self.unconverged_refinements += unconverged_refinements;
        self.unconverged_integrals += unconverged_integrals;
        self.quadrature_days += quadrature_days;
    }
}
