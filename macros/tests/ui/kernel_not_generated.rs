// A typed call of a kernel that was not generated does not compile (the object-safe
// `Dynamics` path answers `KernelNotGenerated` at run time instead).
gendyn::robot! {
    name: Arm,
    urdf: "../../../../robots/urdf/planar2.urdf",
}

fn main() {
    use gendyn::nalgebra::SVector;
    let q = SVector::<f64, 2>::new(0.3, -0.5);
    let _ = Arm::coriolis_matrix(&q, &q);
}
