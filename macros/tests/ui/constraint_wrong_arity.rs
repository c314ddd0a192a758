// A built-in called with the wrong number of arguments.
gendyn::robot! {
    name: Arm,
    urdf: "../../../../robots/urdf/planar2.urdf",
    constraints: {
        tilt = axis("tip").x,
    },
}

fn main() {}
