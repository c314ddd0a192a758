// An unknown link in : the error is at that string.
gendyn::robot! {
    name: Arm,
    urdf: "../../../../robots/urdf/planar2.urdf",
    links: ["tpi"],
}

fn main() {}
