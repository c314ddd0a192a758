// A constraint that does not parse: the error is at the offending token.
gendyn::robot! {
    name: Arm,
    urdf: "../../../../robots/urdf/planar2.urdf",
    constraints: {
        hold = {
            let a = q(0) +;
            a
        },
    },
}

fn main() {}
