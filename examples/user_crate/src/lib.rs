//! A user crate: the generated `Arm` type from `build.rs`, used through the `gendyn` facade.
//!
//! ```
//! use gendyn::nalgebra::SVector;
//! use gendyn_example_user_crate::Arm;
//!
//! let q = SVector::<f64, 2>::new(0.3, -0.5);
//! let qd = SVector::<f64, 2>::new(0.1, 0.2);
//! let m = Arm::mass_matrix(&q);               // SMatrix<f64, 2, 2>, no allocation
//! let tau = Arm::inverse_dynamics(&q, &qd, &SVector::zeros());
//! let qdd = Arm::forward_dynamics(&q, &qd, &tau);
//! assert!(qdd.norm() < 1e-12);                // ABA(RNEA(q̈ = 0)) = 0
//! assert!((m - m.transpose()).norm() == 0.0);
//! let (tip, _jacobian_world) = Arm::link_tip(&q);
//! assert!((tip.translation().x - (0.3f64.cos() + 0.8 * (-0.2f64).cos())).abs() < 1e-12);
//! ```
//!
//! The constraint set `circle` (see `build.rs`) is the type `ArmCircle`: `A q̈ = b` with
//! the parameters (`ArmCircleParams`, by name) and the reference signal (value and two time
//! derivatives, `ReferenceSignals`) as arguments, the rows as `ArmCircleTerms`.
//!
//! ```
//! use gendyn::nalgebra::{SVector, Vector1};
//! use gendyn::ReferenceSignals;
//! use gendyn_example_user_crate::{Arm, ArmCircle, ArmCircleParams};
//!
//! assert_eq!(ArmCircle::PARAMETERS, ["cx", "r", "cz"]);
//! let params = ArmCircleParams { cx: 1.0, r: 0.5, cz: 0.2 };
//! let angle = ReferenceSignals {
//!     value: Vector1::new(0.3),
//!     rate: Vector1::new(2.0),
//!     acceleration: Vector1::new(0.0),
//! };
//! let q = SVector::<f64, 2>::new(0.3, -0.5);
//! let qd = SVector::<f64, 2>::new(0.1, 0.2);
//! let terms = ArmCircle::terms(&q, &qd, 0.0, &params, &angle);
//! // A is the tip's x and z Jacobian rows; a q̈ solving A q̈ = b keeps Φ̈ = 0.
//! let qdd = terms.a.lu().solve(&terms.b).unwrap();
//! let tau = Arm::inverse_dynamics(&q, &qd, &qdd); // the torque that realises it
//! assert!(tau.iter().all(|x| x.is_finite()));
//! ```

#[allow(clippy::all, unused)]
mod arm {
    include!(concat!(env!("OUT_DIR"), "/arm.rs"));
}

pub use arm::{Arm, ArmCircle, ArmCircleParams, ArmCircleTerms};

/// Gravity torque at `q` through the runtime's `Dynamics` trait (the same call works on the
/// generic `ModelDynamics`).
pub fn gravity(q: [f64; 2]) -> Result<[f64; 2], gendyn::DynamicsError> {
    use gendyn::Dynamics;
    let mut g = [0.0; 2];
    Arm.gravity_torque(&q, &mut g)?;
    Ok(g)
}

#[cfg(test)]
mod tests {
    #[test]
    fn generated_gravity_matches_the_generic_model() {
        use gendyn::{Dynamics, Model, ModelDynamics};
        let model =
            Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/urdf/planar2.urdf"))
                .unwrap();
        let mut generic = ModelDynamics::new(model);
        let q = [0.7, -1.1];
        let mut g = [0.0; 2];
        generic.gravity_torque(&q, &mut g).unwrap();
        let ours = super::gravity(q).unwrap();
        // Equal up to rounding: on FMA machines the generated body fuses products.
        assert!(
            (ours[0] - g[0]).abs() < 1e-12 && (ours[1] - g[1]).abs() < 1e-12,
            "{ours:?} vs {g:?}"
        );
    }
}
