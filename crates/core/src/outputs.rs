//! The quantities the gear reports, declared once: the [`Outputs`] struct, the
//! [`OutputId`] of each, their order, names, units, value references and the
//! dependencies the FMU's model structure states are all generated from the one list
//! in `declare_outputs!` below.

/// Which inputs and parameters an output depends on during initialisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InitialDependencies {
    /// These inputs and parameters, by name.
    Listed(&'static [&'static str]),
    /// Those of the tyre loads (the side force, the aligning moment or both): the
    /// contact geometry and initial state every tyre shares, and the parameters each
    /// model of the tyre registry declares for that load.
    TyreLoads {
        side_force: bool,
        aligning_moment: bool,
    },
}

/// What one output is.
#[derive(Debug, Clone, Copy)]
pub struct OutputSpec {
    pub id: OutputId,
    /// The FMU value reference (explicit and stable, never reused).
    pub value_reference: u32,
    pub name: &'static str,
    pub unit: &'static str,
    pub display_unit: Option<&'static str>,
    pub description: &'static str,
    /// The inputs it depends on directly (no integration in between).
    pub feedthrough: &'static [&'static str],
    pub initial_dependencies: InitialDependencies,
}

macro_rules! declare_outputs {
    ($(
        $(#[doc = $doc:literal])*
        $field:ident: $id:ident = $vr:literal, $name:literal, $unit:literal, $display:expr,
            $description:literal, feedthrough $feed:expr, initial $initial:expr;
    )*) => {
        /// Quantities users read at the current instant.
        #[derive(Debug, Clone, Copy, PartialEq, Default)]
        pub struct Outputs {
            $($(#[doc = $doc])* pub $field: f64,)*
            /// The inputs at the same instant (not outputs of the FMU).
            pub speed: f64,
            pub load: f64,
        }

        /// One output, in the order of [`OUTPUTS`].
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum OutputId {
            $($id,)*
        }

        /// Every output, in value-reference order.
        pub const OUTPUTS: [OutputSpec; [$($vr),*].len()] = [$(
            OutputSpec {
                id: OutputId::$id,
                value_reference: $vr,
                name: $name,
                unit: $unit,
                display_unit: $display,
                description: $description,
                feedthrough: $feed,
                initial_dependencies: $initial,
            },
        )*];

        impl Outputs {
            /// The outputs in the order of [`OUTPUTS`], so that a reader indexes
            /// instead of branching (a get of several outputs otherwise takes an
            /// unpredictable branch per value).
            #[inline]
            pub fn in_order(&self) -> [f64; OUTPUTS.len()] {
                [$(self.$field),*]
            }
        }
    };
}

declare_outputs! {
    psi: Psi = 2, "psi", "rad", Some("deg"),
        "Yaw (torsion) angle of the gear about the swivel axis",
        feedthrough &[], initial InitialDependencies::Listed(&["psi0"]);
    // A jump of the yaw rate or the steering angle is an impulse: ψ̇ jumps with it
    // (model::yaw_rate_jump).
    psi_dot: PsiDot = 3, "psiDot", "rad/s", Some("deg/s"),
        "Yaw rate",
        feedthrough &["yawRate", "steeringAngle"], initial InitialDependencies::Listed(&["psiDot0"]);
    /// Front-contact lateral deflection y₁.
    y: Y = 4, "y", "m", None,
        "Lateral tyre deflection at the front contact point (y1)",
        feedthrough &[], initial InitialDependencies::Listed(&["y0"]);
    /// Relaxed slip angle y₁/σ.
    alpha: Alpha = 5, "alpha", "rad", Some("deg"),
        "Slip angle y1/sigma",
        feedthrough &[], initial InitialDependencies::Listed(&["sigma", "y0"]);
    fy: Fy = 6, "Fy", "N", None,
        "Tyre side force",
        feedthrough &["Fz"],
        initial InitialDependencies::TyreLoads { side_force: true, aligning_moment: false };
    mz: Mz = 7, "Mz", "N.m", None,
        "Tyre self-aligning moment",
        feedthrough &["Fz"],
        initial InitialDependencies::TyreLoads { side_force: false, aligning_moment: true };
    /// M_s = M_z − e·F_y.
    swivel_moment: Ms = 8, "Ms", "N.m", None,
        "Tyre moment about the swivel axis Ms = Mz - e Fy",
        feedthrough &["Fz"],
        initial InitialDependencies::TyreLoads { side_force: true, aligning_moment: true };
    /// M_d = −(κ/max(V, V_min)) a² c_Fα F_z (ψ̇ + r).
    damping_moment: Md = 9, "Md", "N.m", None,
        "Tyre damping moment Md = -(kappa/max(V, vMin)) a^2 cFalpha Fz (psiDot + yawRate)",
        feedthrough &["V", "Fz", "yawRate", "steeringAngle"],
        initial InitialDependencies::Listed(&["V", "Fz", "kappa", "vMin", "a", "cFalpha", "psiDot0"]);
    /// Travelled distance s = ∫V dt.
    distance: Distance = 10, "s", "m", None,
        "Distance rolled since the start",
        feedthrough &[], initial InitialDependencies::Listed(&[]);
    /// −F_y sin ψ: the side force turned into the airframe's longitudinal axis.
    fx_airframe: FxAirframe = 11, "FxAirframe", "N", None,
        "The gear's force on the airframe at the swivel point, airframe longitudinal axis: -Fy sin(psi)",
        feedthrough &["Fz"],
        initial InitialDependencies::TyreLoads { side_force: true, aligning_moment: false };
    /// F_y cos ψ: the side force in the airframe's lateral axis.
    fy_airframe: FyAirframe = 12, "FyAirframe", "N", None,
        "The gear's force on the airframe at the swivel point, airframe lateral axis: Fy cos(psi)",
        feedthrough &["Fz"],
        initial InitialDependencies::TyreLoads { side_force: true, aligning_moment: false };
    /// c (ψ̇ − δ̇) + k(ψ − δ) − T_s: what the structure and the steering pass on.
    mz_airframe: MzAirframe = 13, "MzAirframe", "N.m", None,
        "The gear's yaw moment on the airframe about the swivel axis: c (psiDot - der(steeringAngle)) + k(psi - steeringAngle) - steeringTorque",
        feedthrough &["yawRate", "steeringAngle", "steeringTorque"],
        initial InitialDependencies::Listed(&[
            "steeringAngle", "steeringTorque", "c", "b0", "b1", "b2", "b3", "psi0", "psiDot0",
        ]);
}

// `OutputId as usize` indexes `OUTPUTS` and `Outputs::in_order`.
const _: () = {
    let mut i = 0;
    while i < OUTPUTS.len() {
        assert!(OUTPUTS[i].id as usize == i);
        if i > 0 {
            assert!(OUTPUTS[i - 1].value_reference < OUTPUTS[i].value_reference);
        }
        i += 1;
    }
};

impl OutputId {
    pub fn spec(self) -> &'static OutputSpec {
        &OUTPUTS[self as usize]
    }

    pub fn pick(self, o: &Outputs) -> f64 {
        o.in_order()[self as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_output_picks_its_own_field() {
        let o = Outputs {
            psi: 1.0,
            psi_dot: 2.0,
            y: 3.0,
            alpha: 4.0,
            fy: 5.0,
            mz: 6.0,
            swivel_moment: 7.0,
            damping_moment: 8.0,
            speed: 9.0,
            load: 10.0,
            distance: 11.0,
            fx_airframe: 12.0,
            fy_airframe: 13.0,
            mz_airframe: 14.0,
        };
        let expected = [
            ("psi", o.psi),
            ("psiDot", o.psi_dot),
            ("y", o.y),
            ("alpha", o.alpha),
            ("Fy", o.fy),
            ("Mz", o.mz),
            ("Ms", o.swivel_moment),
            ("Md", o.damping_moment),
            ("s", o.distance),
            ("FxAirframe", o.fx_airframe),
            ("FyAirframe", o.fy_airframe),
            ("MzAirframe", o.mz_airframe),
        ];
        assert_eq!(OUTPUTS.len(), expected.len());
        for (spec, (name, value)) in OUTPUTS.iter().zip(expected) {
            assert_eq!(spec.name, name);
            assert_eq!(spec.id.pick(&o), value, "{name}");
            assert_eq!(spec.id.spec().name, name);
        }
    }
}
