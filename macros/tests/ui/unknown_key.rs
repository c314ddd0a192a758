// An unknown key in the macro input.
gendyn::robot! {
    name: Arm,
    urdf: "../../../../robots/urdf/planar2.urdf",
    kernel: ["aba"],
}

fn main() {}
