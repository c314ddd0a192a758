// An unknown function: the error points at it and suggests the closest one.
gendyn::robot! {
    name: Arm,
    urdf: "../../../../robots/urdf/planar2.urdf",
    constraints: {
        hold = sine(q(0)) - 0.5,
    },
}

fn main() {}
