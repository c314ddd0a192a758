// An unknown optional kernel: the error lists or suggests the names.
gendyn::robot! {
    name: Arm,
    urdf: "../../../../robots/urdf/planar2.urdf",
    kernels: ["abba"],
}

fn main() {}
