// A robot with constraints compiles, and the generated types implement the runtime traits.
gendyn::robot! {
    name: Arm,
    urdf: "../../../../robots/urdf/planar2.urdf",
    links: ["tip"],
    kernels: ["aba", "constraint-derivatives"],
    constraints: {
        reach = {
            let p = position("tip");
            [p.x - param("x0"), p.z - reference("height", 0)]
        },
        glide = dot(axis("link2", 2), velocity("tip")),
    },
}

fn takes(_: impl gendyn::Constraint, _: impl gendyn::Dynamics) {}

fn main() {
    takes(ArmReach, Arm);
    takes(ArmGlide, Arm);
    assert_eq!(ArmReach::ROWS, 2);
    assert_eq!(ArmGlide::HOLONOMIC_ROWS, 0);
}
