// Forward dynamics is generated without being asked for: every simulation needs it.
gendyn::robot! {
    name: Arm,
    urdf: "../../../../robots/urdf/planar2.urdf",
}

fn main() {
    use gendyn::nalgebra::SVector;
    let (q, qd) = (SVector::<f64, 2>::new(0.3, -0.5), SVector::<f64, 2>::new(0.1, 0.2));
    let tau = Arm::inverse_dynamics(&q, &qd, &SVector::zeros());
    assert!(Arm::forward_dynamics(&q, &qd, &tau).norm() < 1e-12);
}
