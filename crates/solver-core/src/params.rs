//! The 37 parameters of the roller model, named as in docs/model.md, and their
//! validation: the 22 of sections 1-3, the 14 element-law parameters of section 11
//! and the seat height `h_s` of section 13.

use std::fmt;

/// What physical kind a parameter is; decides its unit, the values that make a
/// model ([`ParamKind::admits`]) and those that make a roller
/// ([`ParamKind::plausible`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamKind {
    /// A mass in kg; finite and > 0; a roller's from 1e-3 to 1e6.
    Mass,
    /// A pitch moment of inertia in kg m^2; finite and > 0; a roller's from 1e-4 to 1e7.
    Inertia,
    /// A spring stiffness in N/m; finite and > 0; a roller's from 1 to 1e10.
    Stiffness,
    /// A viscous damping coefficient in N s/m; finite and >= 0; a roller's up to 1e8.
    Damping,
    /// A signed longitudinal coordinate in m (docs/model.md section 1); finite; a
    /// roller's from -20 to 20.
    Distance,
    /// A structural loss factor `eta` (docs/model.md section 11); 0 <= eta <= 2.
    LossFactor,
    /// A high-frequency over static stiffness ratio `r` (section 11); 1 <= r <= 10.
    StiffnessRatio,
    /// A transition frequency `fz` in Hz (section 11); finite and > 0; a roller's
    /// from 1e-2 to 1e4.
    Frequency,
    /// A fractional order `a` (section 11); 0 < a <= 1.
    FractionalOrder,
    /// A height in m (the seat above the cab's CG, section 13); finite and > 0; a
    /// roller's from 1e-3 to 10.
    Height,
}

impl ParamKind {
    /// The SI unit of a parameter of this kind.
    pub const fn unit(self) -> &'static str {
        match self {
            Self::Mass => "kg",
            Self::Inertia => "kg m^2",
            Self::Stiffness => "N/m",
            Self::Damping => "N s/m",
            Self::Distance | Self::Height => "m",
            Self::LossFactor | Self::StiffnessRatio | Self::FractionalOrder => "-",
            Self::Frequency => "Hz",
        }
    }

    /// ` (unit)` for error messages, nothing for a dimensionless kind.
    pub fn unit_suffix(self) -> String {
        match self.unit() {
            "-" => String::new(),
            u => format!(" ({u})"),
        }
    }

    /// The admissible range, in words, for error messages.
    pub const fn requirement(self) -> &'static str {
        match self {
            Self::Mass | Self::Inertia | Self::Stiffness | Self::Frequency | Self::Height => {
                "finite and > 0"
            }
            Self::Damping => "finite and >= 0",
            Self::Distance => "finite",
            Self::LossFactor => "in [0, 2]",
            Self::StiffnessRatio => "in [1, 10]",
            Self::FractionalOrder => "in (0, 1]",
        }
    }

    /// Whether `value` makes a model: the matrices of docs/model.md are defined and
    /// its masses invertible. The limit cases the tests take (a cab of 1e9 kg, a seat
    /// of 1e-6 kg) are such values.
    pub fn admits(self, value: f64) -> bool {
        value.is_finite()
            && match self {
                Self::Mass | Self::Inertia | Self::Stiffness | Self::Frequency | Self::Height => {
                    value > 0.0
                }
                Self::Damping => value >= 0.0,
                Self::Distance => true,
                Self::LossFactor => (0.0..=2.0).contains(&value),
                Self::StiffnessRatio => (1.0..=10.0).contains(&value),
                Self::FractionalOrder => value > 0.0 && value <= 1.0,
            }
    }

    /// The range `[lo, hi]` of a roller's parameter of this kind (a fractional order
    /// excludes its 0): every roller cabsweep is for, with room to spare, and nothing
    /// that is none. A study is refused outside it (study-spec); the solver is tested
    /// over the whole of it, and its iterations are bounded for any value it
    /// [admits](ParamKind::admits).
    pub const fn range(self) -> (f64, f64) {
        match self {
            Self::Mass => (1e-3, 1e6),
            Self::Inertia => (1e-4, 1e7),
            Self::Stiffness => (1.0, 1e10),
            Self::Damping => (0.0, 1e8),
            Self::Distance => (-20.0, 20.0),
            Self::LossFactor => (0.0, 2.0),
            Self::StiffnessRatio => (1.0, 10.0),
            Self::Frequency => (1e-2, 1e4),
            Self::FractionalOrder => (0.0, 1.0),
            Self::Height => (1e-3, 10.0),
        }
    }

    /// What a parameter of this kind is, in words: `mass`, `loss factor`.
    pub const fn noun(self) -> &'static str {
        match self {
            Self::Mass => "mass",
            Self::Inertia => "pitch inertia",
            Self::Stiffness => "stiffness",
            Self::Damping => "damping",
            Self::Distance => "position",
            Self::LossFactor => "loss factor",
            Self::StiffnessRatio => "stiffness ratio",
            Self::Frequency => "transition frequency",
            Self::FractionalOrder => "fractional order",
            Self::Height => "height",
        }
    }

    /// [`ParamKind::range`] in words: `from 1e-3 to 1e6 kg`.
    pub fn range_words(self) -> String {
        let text = |v: f64| {
            if v == 0.0 || (1e-2..1e4).contains(&v.abs()) {
                format!("{v}")
            } else {
                format!("{v:e}")
            }
        };
        let (lo, hi) = self.range();
        let unit = match self.unit() {
            "-" => String::new(),
            u => format!(" {u}"),
        };
        match self {
            Self::FractionalOrder => format!("above {} and at most {}", text(lo), text(hi)),
            _ => format!("from {} to {}{unit}", text(lo), text(hi)),
        }
    }

    /// Whether `value` is within [`ParamKind::range`].
    pub fn plausible(self, value: f64) -> bool {
        let (lo, hi) = self.range();
        match self {
            Self::FractionalOrder => value > lo && value <= hi,
            _ => (lo..=hi).contains(&value),
        }
    }

    /// Whether this kind belongs to an element law (docs/model.md section 11) rather
    /// than to the masses, springs, dampers and geometry of sections 1-3.
    pub const fn is_law(self) -> bool {
        matches!(
            self,
            Self::LossFactor | Self::StiffnessRatio | Self::Frequency | Self::FractionalOrder
        )
    }
}

macro_rules! define_params {
    ($( $variant:ident, $field:ident, $name:literal, $kind:ident, $reference:expr, $doc:literal; )*) => {
        /// One of the 37 model parameters; [`Param::name`] is its docs/model.md name.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Param {
            $( #[doc = $doc] $variant, )*
        }

        impl Param {
            /// All parameters in docs/model.md order (masses, seat, mounts, drum, tire,
            /// distances, the element laws of section 11, then the seat height of section 13).
            pub const ALL: [Param; 37] = [$( Param::$variant ),*];

            /// The parameter's name as written in docs/model.md (`m_s`, `I_c`, `k_c1`, `l7`, ...).
            pub const fn name(self) -> &'static str {
                match self { $( Param::$variant => $name ),* }
            }

            /// The parameter's physical kind (unit and admissible range).
            pub const fn kind(self) -> ParamKind {
                match self { $( Param::$variant => ParamKind::$kind ),* }
            }

            /// What the parameter is, in a sentence with its unit (its doc comment).
            pub const fn description(self) -> &'static str {
                match self { $( Param::$variant => $doc ),* }
            }

            /// The parameter with docs/model.md name `name`, if there is one (case-sensitive).
            pub fn from_name(name: &str) -> Option<Param> {
                Param::ALL.into_iter().find(|p| p.name() == name)
            }
        }

        /// Values of the 37 parameters, SI units (kg, kg m^2, N/m, N s/m, m, Hz).
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Params {
            $( #[doc = $doc] pub $field: f64, )*
        }

        impl Params {
            /// The embedded reference roller: engineering estimates for a ~12 t
            /// single-drum vibratory roller (README, "The reference roller").
            pub const REFERENCE: Params = Params { $( $field: $reference ),* };

            /// The value of parameter `p`.
            pub const fn get(&self, p: Param) -> f64 {
                match p { $( Param::$variant => self.$field ),* }
            }

            /// The values of all 37, in [`Param::ALL`]'s order.
            pub const fn values(&self) -> [f64; 37] {
                [$( self.$field ),*]
            }

            /// Sets parameter `p` to `value` (not validated; see [`Params::validate`]).
            pub fn set(&mut self, p: Param, value: f64) {
                match p { $( Param::$variant => self.$field = value ),* }
            }
        }
    };
}

define_params! {
    MS,  m_s,  "m_s",  Mass,      90.0,    "Seat (with driver) mass, kg.";
    MC,  m_c,  "m_c",  Mass,      1200.0,  "Cab mass, kg.";
    IC,  i_c,  "I_c",  Inertia,   1000.0,  "Cab pitch moment of inertia about its CG, kg m^2.";
    MB,  m_b,  "m_b",  Mass,      9000.0,  "Vehicle body (frame) mass, kg.";
    IB,  i_b,  "I_b",  Inertia,   18000.0, "Body pitch moment of inertia about its CG, kg m^2.";
    KS,  k_s,  "k_s",  Stiffness, 1.2e4,   "Seat suspension stiffness, N/m.";
    CS,  c_s,  "c_s",  Damping,   7.0e2,   "Seat suspension damping, N s/m.";
    KC1, k_c1, "k_c1", Stiffness, 1.3e5,   "Cab mount 1 (front) stiffness, N/m.";
    CC1, c_c1, "c_c1", Damping,   3.0e3,   "Cab mount 1 (front) damping, N s/m.";
    KC2, k_c2, "k_c2", Stiffness, 1.3e5,   "Cab mount 2 (rear) stiffness, N/m.";
    CC2, c_c2, "c_c2", Damping,   3.0e3,   "Cab mount 2 (rear) damping, N s/m.";
    KD,  k_d,  "k_d",  Stiffness, 3.1e6,   "Drum isolator stiffness, N/m.";
    CD,  c_d,  "c_d",  Damping,   3.1e4,   "Drum isolator damping, N s/m.";
    KT,  k_t,  "k_t",  Stiffness, 1.2e6,   "Tire stiffness, N/m.";
    CT,  c_t,  "c_t",  Damping,   5.0e3,   "Tire damping, N s/m.";
    L1,  l1,   "l1",   Distance,  0.25,    "Seat position on the cab, from the cab CG (m, + towards the drum).";
    L2,  l2,   "l2",   Distance,  0.75,    "Mount 1 position on the cab: at +l2 from the cab CG (m).";
    L3,  l3,   "l3",   Distance,  0.75,    "Mount 2 position on the cab: at -l3 from the cab CG (m).";
    L4,  l4,   "l4",   Distance,  -0.95,   "Mount 2 position on the body: at +l4 from the body CG (m).";
    L5,  l5,   "l5",   Distance,  1.4,     "Tire position on the body: at -l5 from the body CG (m).";
    L6,  l6,   "l6",   Distance,  0.55,    "Mount 1 position on the body: at +l6 from the body CG (m).";
    L7,  l7,   "l7",   Distance,  1.6,     "Drum isolator position on the body: at +l7 from the body CG (m).";
    ETAS,  eta_s,  "eta_s",  LossFactor,      0.0,  "Seat structural loss factor (-).";
    ETAC1, eta_c1, "eta_c1", LossFactor,      0.0,  "Cab mount 1 structural loss factor (-).";
    ETAC2, eta_c2, "eta_c2", LossFactor,      0.0,  "Cab mount 2 structural loss factor (-).";
    ETAD,  eta_d,  "eta_d",  LossFactor,      0.0,  "Drum isolator structural loss factor (-).";
    ETAT,  eta_t,  "eta_t",  LossFactor,      0.0,  "Tire structural loss factor (-).";
    RC1,   r_c1,   "r_c1",   StiffnessRatio,  1.0,  "Cab mount 1 high-frequency over static stiffness (-).";
    RC2,   r_c2,   "r_c2",   StiffnessRatio,  1.0,  "Cab mount 2 high-frequency over static stiffness (-).";
    RD,    r_d,    "r_d",    StiffnessRatio,  1.0,  "Drum isolator high-frequency over static stiffness (-).";
    FZC1,  fz_c1,  "fz_c1",  Frequency,       10.0, "Cab mount 1 Zener transition frequency (Hz).";
    FZC2,  fz_c2,  "fz_c2",  Frequency,       10.0, "Cab mount 2 Zener transition frequency (Hz).";
    FZD,   fz_d,   "fz_d",   Frequency,       10.0, "Drum isolator Zener transition frequency (Hz).";
    AC1,   a_c1,   "a_c1",   FractionalOrder, 1.0,  "Cab mount 1 fractional order of the Zener term (-).";
    AC2,   a_c2,   "a_c2",   FractionalOrder, 1.0,  "Cab mount 2 fractional order of the Zener term (-).";
    AD,    a_d,    "a_d",    FractionalOrder, 1.0,  "Drum isolator fractional order of the Zener term (-).";
    HS,    h_s,    "h_s",    Height,          0.8,  "Seat height above the cab CG, where cab pitch is felt fore and aft (m).";
}

/// The laws of [`Params::with_rubber`], in words.
pub const RUBBER_EXAMPLE: &str = "both cab mounts eta 0.2, r 1.3, fz 10 Hz, a 0.6; drum isolator eta 0.15, r 1.2; seat and tire eta 0.1";

impl Default for Params {
    fn default() -> Self {
        Self::REFERENCE
    }
}

impl fmt::Display for Param {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A parameter set that is not a physical roller.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// A parameter outside its admissible range.
    #[error("parameter `{param}` = {value} is not physical: it must be {}{}", param.kind().requirement(), param.kind().unit_suffix())]
    Range {
        /// The offending parameter.
        param: Param,
        /// Its value.
        value: f64,
    },
    /// Two elements that are a body's only supports meet at one point of it (the
    /// signed coordinates `a` and `-b` coincide): the body turns freely about that
    /// point and the stiffness matrix is singular.
    #[error(
        "`{a}` = {a_value} and `{b}` = {b_value} put {what} at one point ({a} + {b} = 0): the body can turn freely about it, and the stiffness matrix is singular"
    )]
    Singular {
        /// The first coordinate's parameter (`l2`, `l7`).
        a: Param,
        /// Its value.
        a_value: f64,
        /// The second's (`l3`, `l5`), whose element sits at `-b`.
        b: Param,
        /// Its value.
        b_value: f64,
        /// What meets at one point, e.g. "the cab mounts on the cab".
        what: &'static str,
    },
}

impl ParamError {
    /// The parameter named first.
    pub fn param(&self) -> Param {
        match self {
            Self::Range { param, .. } => *param,
            Self::Singular { a, .. } => *a,
        }
    }

    /// Its value.
    pub fn value(&self) -> f64 {
        match self {
            Self::Range { value, .. } => *value,
            Self::Singular { a_value, .. } => *a_value,
        }
    }
}

/// Something admissible but suspicious about a parameter set; data, never printed here.
#[derive(Clone, Debug, PartialEq)]
pub enum Warning {
    /// The mounts' spacing on the cab (l2 + l3) differs from their spacing on
    /// the body (l6 - l4): the mounts are then not vertical.
    MountSpacingMismatch {
        /// l2 + l3, m.
        on_cab: f64,
        /// l6 - l4, m.
        on_body: f64,
    },
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::MountSpacingMismatch { on_cab, on_body } => write!(
                f,
                "cab mount spacing on the cab, l2 + l3 = {on_cab} m, differs from that on the body, l6 - l4 = {on_body} m"
            ),
        }
    }
}

impl Params {
    /// The paper's mass-stiffness distribution (docs/model.md section 7):
    /// `k_c1, k_c2` times `alpha`, `m_c` divided by `alpha`; `I_c` unchanged.
    pub fn with_alpha(mut self, alpha: f64) -> Self {
        self.k_c1 *= alpha;
        self.k_c2 *= alpha;
        self.m_c /= alpha;
        self
    }

    /// Rubber laws (docs/model.md section 11) on every element, as
    /// [`RUBBER_EXAMPLE`] says: the example the benchmark and the numerics
    /// fingerprint run the law route with.
    pub fn with_rubber(mut self) -> Self {
        (self.eta_c1, self.eta_c2, self.r_c1, self.r_c2) = (0.2, 0.2, 1.3, 1.3);
        (self.fz_c1, self.fz_c2, self.a_c1, self.a_c2) = (10.0, 10.0, 0.6, 0.6);
        (self.eta_d, self.r_d, self.eta_s, self.eta_t) = (0.15, 1.2, 0.1, 0.1);
        self
    }

    /// The first parameter outside its roller's range ([`ParamKind::plausible`]), with
    /// its value: what a study may not ask for.
    pub fn implausible(&self) -> Option<(Param, f64)> {
        Param::ALL.into_iter().map(|p| (p, self.get(p))).find(|&(p, v)| !p.kind().plausible(v))
    }

    /// Checks every parameter's range; returns the warnings of an admissible set.
    pub fn validate(&self) -> Result<Vec<Warning>, ParamError> {
        for param in Param::ALL {
            let value = self.get(param);
            if !param.kind().admits(value) {
                return Err(ParamError::Range { param, value });
            }
        }
        // The cab stands on its two mounts only (at +l2 and -l3 on it; the seat is
        // a mass on a spring, no support), the body on the tire and the drum (at -l5
        // and +l7). Two supports at one point leave the body free to turn about it.
        // Below a relative 1e-12 the coordinates are taken to coincide.
        for (a, b, what) in [
            (Param::L2, Param::L3, "the cab mounts on the cab"),
            (Param::L7, Param::L5, "the tire and the drum on the body"),
        ] {
            let (va, vb) = (self.get(a), self.get(b));
            if (va + vb).abs() <= 1e-12 * (va.abs() + vb.abs()) {
                return Err(ParamError::Singular { a, a_value: va, b, b_value: vb, what });
            }
        }
        let on_cab = self.l2 + self.l3;
        let on_body = self.l6 - self.l4;
        let scale = on_cab.abs().max(on_body.abs()).max(1.0);
        let mut warnings = Vec::new();
        if (on_cab - on_body).abs() > 1e-9 * scale {
            warnings.push(Warning::MountSpacingMismatch { on_cab, on_body });
        }
        Ok(warnings)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_are_unique() {
        for p in Param::ALL {
            assert_eq!(Param::from_name(p.name()), Some(p));
        }
        let mut names: Vec<_> = Param::ALL.iter().map(|p| p.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), 37);
        assert_eq!(Param::from_name("k_x"), None);
    }

    #[test]
    fn get_set_round_trip() {
        let mut p = Params::REFERENCE;
        for (i, param) in Param::ALL.into_iter().enumerate() {
            p.set(param, 1000.0 + i as f64);
        }
        for (i, param) in Param::ALL.into_iter().enumerate() {
            assert_eq!(p.get(param).to_bits(), (1000.0 + i as f64).to_bits());
        }
    }

    #[test]
    fn reference_is_valid_and_mounts_are_vertical() {
        assert_eq!(Params::REFERENCE.validate(), Ok(vec![]));
    }

    #[test]
    fn non_physical_values_are_named() {
        let mut p = Params::REFERENCE;
        p.k_s = -1.0;
        let err = p.validate().unwrap_err();
        assert_eq!(err.param(), Param::KS);
        let msg = err.to_string();
        assert!(msg.contains("k_s") && msg.contains("-1") && msg.contains("> 0"), "{msg}");

        let mut p = Params::REFERENCE;
        p.c_t = 0.0;
        assert!(p.validate().is_ok(), "zero damping is admissible");
        p.c_t = f64::NAN;
        assert_eq!(p.validate().unwrap_err().param(), Param::CT);

        let mut p = Params::REFERENCE;
        p.l4 = -2.0;
        assert!(matches!(p.validate().unwrap().as_slice(), [Warning::MountSpacingMismatch { .. }]));
        p.l7 = f64::INFINITY;
        assert_eq!(p.validate().unwrap_err().param(), Param::L7);
    }

    /// The smallest eigenvalue of the stiffness matrix `K = sum k_e g_e g_e^T`, by
    /// cyclic Jacobi rotations (K is symmetric), relative to the largest.
    fn stiffness_condition(p: &Params) -> f64 {
        let mut k = [[0.0f64; 5]; 5];
        for e in crate::model::elements(p) {
            for i in 0..5 {
                for j in 0..5 {
                    k[i][j] += e.k * e.g[i] * e.g[j];
                }
            }
        }
        for _ in 0..100 {
            for i in 0..5 {
                for j in i + 1..5 {
                    if k[i][j].abs() < 1e-300 {
                        continue;
                    }
                    let theta = (k[j][j] - k[i][i]) / (2.0 * k[i][j]);
                    // signum(+0.0) = 1: theta = 0 gives t = 1, a rotation by pi / 4.
                    let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                    let (c, s) = (1.0 / (t * t + 1.0).sqrt(), t / (t * t + 1.0).sqrt());
                    for r in 0..5 {
                        let (a, b) = (k[r][i], k[r][j]);
                        k[r][i] = c * a - s * b;
                        k[r][j] = s * a + c * b;
                    }
                    for r in 0..5 {
                        let (a, b) = (k[i][r], k[j][r]);
                        k[i][r] = c * a - s * b;
                        k[j][r] = s * a + c * b;
                    }
                }
            }
        }
        let eig: Vec<f64> = (0..5).map(|i| k[i][i].abs()).collect();
        eig.iter().copied().fold(f64::INFINITY, f64::min) / eig.iter().copied().fold(0.0, f64::max)
    }

    #[test]
    fn rollers_with_a_singular_stiffness_matrix_are_rejected_naming_the_parameters() {
        // The rule against an independent check: the stiffness matrix's smallest
        // eigenvalue (Jacobi, relative to the largest) goes to zero as l3 -> -l2 and
        // as l5 -> -l7, as the square of the gap (the supports' moment arm about their
        // midpoint: ratio 100 per decade within 5 %), and
        // is far from zero for the reference roller; at the coincidence validation
        // names both parameters.
        assert!(stiffness_condition(&Params::REFERENCE) > 1e-4);
        fn cab(p: &mut Params, gap: f64) {
            p.l3 = -p.l2 + gap;
        }
        fn body(p: &mut Params, gap: f64) {
            p.l5 = -p.l7 + gap;
        }
        for (set, a, b) in [(cab as fn(&mut Params, f64), "l2", "l3"), (body, "l7", "l5")] {
            let cond = |gap: f64| {
                let mut p = Params::REFERENCE;
                set(&mut p, gap);
                stiffness_condition(&p)
            };
            let (c1, c2) = (cond(1e-3), cond(1e-4));
            assert!(c1 < 1e-5 && (c1 / c2 - 100.0).abs() < 5.0, "{a}: {c1} {c2}");
            let mut p = Params::REFERENCE;
            set(&mut p, 0.0);
            let msg = p.validate().unwrap_err().to_string();
            assert!(msg.contains(a) && msg.contains(b) && msg.contains("singular"), "{msg}");
            set(&mut p, 1e-3);
            assert!(p.validate().is_ok(), "{a}: 1 mm apart is a roller");
        }
    }

    #[test]
    fn alpha_scales_mounts_and_cab_mass() {
        let p = Params::REFERENCE.with_alpha(1.5);
        assert!((p.k_c1 - 1.95e5).abs() < 1e-9 && (p.k_c2 - 1.95e5).abs() < 1e-9);
        assert!((p.m_c - 800.0).abs() < 1e-12);
        assert!((p.i_c - 1000.0).abs() < 1e-12);
    }
}
