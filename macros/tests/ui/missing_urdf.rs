// A URDF path that does not exist: the error is at the path and names the file.
gendyn::robot! {
    name: Arm,
    urdf: "no/such/robot.urdf",
}

fn main() {}
