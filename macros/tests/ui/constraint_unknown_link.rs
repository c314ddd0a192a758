// An unknown link in a constraint: the error points at the name and suggests the closest link.
gendyn::robot! {
    name: Arm,
    urdf: "../../../../robots/urdf/planar2.urdf",
    constraints: {
        reach = position("tpi").x - 1.0,
    },
}

fn main() {}
