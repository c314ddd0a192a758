//! The generic algorithms over SIMD lanes: the model-driven code, generic over
//! [`Scalar`], instantiated with a [`Lane`] type evaluates `WIDTH` states per pass (the
//! generic model's batch methods). Each lane performs the one-state call's operations in
//! its order (the lane types' `+ − × ÷`, `√` and `sin_cos` are the `f64` ones per lane), so
//! a batch result is bit-identical to the one-state result.
//!
//! The states are gathered into lane values (structure of arrays), the algorithm runs, the
//! results are scattered back; a last, partial block repeats its last state in the unused
//! lanes and writes only its own. The body is compiled once per vector width inside a
//! `#[target_feature]` function chosen at run time ([`crate::scalar::x86_level`]); on other
//! targets (or without AVX2) there is no lane form and callers go state by state.

use super::{crba, gravity_torque, nonlinear_effects, path_coefficients, rnea, Work};
use crate::lanes::Lane;
use crate::model::Model;
use crate::scalar::Scalar;

/// The algorithms the generic model's batch methods run over lanes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum LaneKernel {
    /// [`crba`]: `q` → `M` (`nv²`).
    MassMatrix,
    /// [`nonlinear_effects`]: `q, q̇` → `h`.
    NonlinearEffects,
    /// [`gravity_torque`]: `q` → `g`.
    GravityTorque,
    /// [`rnea`]: `q, q̇, q̈` → `τ`.
    InverseDynamics,
    /// [`path_coefficients`]: `γ, γ′, γ″` → `a, b, c`.
    PathCoefficients,
}

impl LaneKernel {
    /// Entries per state of each input (`q` first; unused inputs 0).
    pub(crate) fn input_widths(self, model: &Model) -> [usize; 3] {
        let (nq, nv) = (model.nq(), model.nv());
        match self {
            LaneKernel::MassMatrix | LaneKernel::GravityTorque => [nq, 0, 0],
            LaneKernel::NonlinearEffects => [nq, nv, 0],
            LaneKernel::InverseDynamics | LaneKernel::PathCoefficients => [nq, nv, nv],
        }
    }

    /// The algorithm on one state (or one block of lanes): `[q, q̇ or γ′, q̈ or γ″]` →
    /// outputs of [`LaneKernel::output_widths`] (unused inputs and outputs ignored).
    #[inline(always)]
    pub(crate) fn apply<S: Scalar>(
        self,
        model: &Model,
        work: &mut Work<S>,
        [q, v, a]: [&[S]; 3],
        [o0, o1, o2]: [&mut [S]; 3],
    ) -> Result<(), crate::error::DynamicsError> {
        match self {
            LaneKernel::MassMatrix => crba(model, work, q, o0),
            LaneKernel::NonlinearEffects => nonlinear_effects(model, work, q, v, o0),
            LaneKernel::GravityTorque => gravity_torque(model, work, q, o0),
            LaneKernel::InverseDynamics => rnea(model, work, q, v, a, o0),
            LaneKernel::PathCoefficients => path_coefficients(model, work, q, v, a, o0, o1, o2),
        }
    }

    /// Entries per state of each output (unused outputs 0).
    pub(crate) fn output_widths(self, model: &Model) -> [usize; 3] {
        let nv = model.nv();
        match self {
            LaneKernel::MassMatrix => [nv * nv, 0, 0],
            LaneKernel::PathCoefficients => [nv, nv, nv],
            _ => [nv, 0, 0],
        }
    }
}

/// Lane-form scratch of one model: the algorithms' [`Work`] over lanes and the gathered
/// inputs and outputs of one block of states.
#[derive(Clone, Debug)]
pub(crate) struct LaneScratch<L> {
    work: Work<L>,
    inputs: [Vec<L>; 3],
    outputs: [Vec<L>; 3],
}

impl<L: Lane + Scalar> LaneScratch<L> {
    fn new(model: &Model) -> Self {
        let (nq, nv) = (model.nq(), model.nv());
        LaneScratch {
            work: Work::new(model),
            inputs: [vec![L::ZERO; nq], vec![L::ZERO; nv], vec![L::ZERO; nv]],
            outputs: [vec![L::ZERO; nv * nv], vec![L::ZERO; nv], vec![L::ZERO; nv]],
        }
    }

    /// Gather the block of `WIDTH` states from `start` (of `count`) of each input whose
    /// width is not 0 into the lanes.
    #[inline(always)]
    fn gather(&mut self, inputs: [&[f64]; 3], widths: [usize; 3], start: usize, count: usize) {
        let last = count - 1;
        for ((lanes, x), width) in self.inputs.iter_mut().zip(inputs).zip(widths) {
            for (k, lane) in lanes.iter_mut().enumerate().take(width) {
                let mut v = [0.0; 8];
                for (l, v) in v.iter_mut().enumerate().take(L::WIDTH) {
                    *v = x[(start + l).min(last) * width + k];
                }
                *lane = L::from_array(v);
            }
        }
    }

    /// Scatter the lanes of each output whose width is not 0 to the block's states (those
    /// before `count`).
    #[inline(always)]
    fn scatter(&self, outputs: [&mut [f64]; 3], widths: [usize; 3], start: usize, count: usize) {
        let states = (count - start).min(L::WIDTH);
        for ((lanes, y), width) in self.outputs.iter().zip(outputs).zip(widths) {
            for (k, lane) in lanes.iter().enumerate().take(width) {
                let v = lane.to_array();
                for (l, v) in v.iter().enumerate().take(states) {
                    y[(start + l) * width + k] = *v;
                }
            }
        }
    }

    /// `kernel` at `count` states (one-coordinate joints only: the configuration is used
    /// as given), inputs checked by the caller.
    #[inline(always)]
    fn run(
        &mut self,
        model: &Model,
        kernel: LaneKernel,
        inputs: [&[f64]; 3],
        [y0, y1, y2]: [&mut [f64]; 3],
        count: usize,
    ) {
        let (win, wout) = (kernel.input_widths(model), kernel.output_widths(model));
        for start in (0..count).step_by(L::WIDTH) {
            self.gather(inputs, win, start, count);
            let [q, v, a] = &self.inputs;
            let [o0, o1, o2] = &mut self.outputs;
            let outputs = [&mut o0[..wout[0]], &mut o1[..wout[1]], &mut o2[..wout[2]]];
            // Sizes are the model's (made for it in `new`): it cannot fail.
            let sized = kernel.apply(model, &mut self.work, [q, v, a], outputs);
            debug_assert!(sized.is_ok());
            self.scatter([&mut *y0, &mut *y1, &mut *y2], wout, start, count);
        }
    }
}

/// The lane scratch of the widest vector type this CPU runs.
#[derive(Clone, Debug)]
pub(crate) enum LaneWork {
    /// AVX-512: eight states per pass.
    #[cfg(target_arch = "x86_64")]
    Eight(Box<LaneScratch<crate::lanes::F64x8>>),
    /// AVX2: four states per pass.
    #[cfg(target_arch = "x86_64")]
    Four(Box<LaneScratch<crate::lanes::F64x4>>),
}

impl LaneWork {
    /// Scratch for `model` at this CPU's width; `None` where there is no lane form (then
    /// go state by state).
    pub(crate) fn for_this_cpu(model: &Model) -> Option<Self> {
        #[cfg(target_arch = "x86_64")]
        {
            use crate::scalar::{x86_level, X86Level};
            match x86_level() {
                X86Level::Avx512 => Some(LaneWork::Eight(Box::new(LaneScratch::new(model)))),
                X86Level::Avx2Fma => Some(LaneWork::Four(Box::new(LaneScratch::new(model)))),
                X86Level::Baseline => None,
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = model;
            None
        }
    }

    /// `kernel` at `count` states stored one after another (widths
    /// [`LaneKernel::input_widths`], [`LaneKernel::output_widths`]; lengths and finiteness
    /// checked by the caller, one-coordinate joints only).
    pub(crate) fn run(
        &mut self,
        model: &Model,
        kernel: LaneKernel,
        inputs: [&[f64]; 3],
        outputs: [&mut [f64]; 3],
        count: usize,
    ) {
        match self {
            // SAFETY: the variant was chosen for this CPU's features (`for_this_cpu`).
            #[cfg(target_arch = "x86_64")]
            LaneWork::Eight(s) => unsafe { run_avx512(s, model, kernel, inputs, outputs, count) },
            // SAFETY: as above.
            #[cfg(target_arch = "x86_64")]
            LaneWork::Four(s) => unsafe { run_avx2(s, model, kernel, inputs, outputs, count) },
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx512f,avx512vl")]
fn run_avx512(
    s: &mut LaneScratch<crate::lanes::F64x8>,
    model: &Model,
    kernel: LaneKernel,
    inputs: [&[f64]; 3],
    outputs: [&mut [f64]; 3],
    count: usize,
) {
    s.run(model, kernel, inputs, outputs, count)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn run_avx2(
    s: &mut LaneScratch<crate::lanes::F64x4>,
    model: &Model,
    kernel: LaneKernel,
    inputs: [&[f64]; 3],
    outputs: [&mut [f64]; 3],
    count: usize,
) {
    s.run(model, kernel, inputs, outputs, count)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::SplitMix64;

    /// A chain with every one-coordinate joint kind and axes along and off the frame axes.
    fn chain() -> Model {
        let joints = [
            ("revolute", "0 0 1", "0 0 0.1", "0 0 0"),
            ("revolute", "1 0 0", "0.1 0 0.2", "0.3 0 0"),
            ("prismatic", "0 1 0", "0 0.2 0", "0 0.2 0"),
            ("revolute", "0.6 0 0.8", "0 0 0.3", "0 0 0.5"),
            ("continuous", "0 1 0", "0.2 0 0", "0.1 0.2 0.3"),
            ("revolute", "0 0 -1", "0 0.1 0.1", "0 0 0"),
        ];
        let mut xml = String::from(r#"<robot name="lanes"><link name="l0"/>"#);
        for (i, (kind, axis, xyz, rpy)) in joints.iter().enumerate() {
            let m = 1.0 + i as f64 * 0.3;
            xml += &format!(
                r#"<link name="l{c}"><inertial><origin xyz="0.02 0.01 {z}" rpy="0.1 0 0.2"/>
                <mass value="{m}"/><inertia ixx="0.03" ixy="0.002" ixz="0.001" iyy="0.02"
                iyz="0.003" izz="0.025"/></inertial></link>
                <joint name="j{i}" type="{kind}"><parent link="l{i}"/><child link="l{c}"/>
                <origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>
                <limit lower="-3" upper="3" effort="10" velocity="2"/></joint>"#,
                c = i + 1,
                z = 0.05 * i as f64,
            );
        }
        xml += "</robot>";
        Model::from_urdf_str(&xml, "lanes.urdf").unwrap()
    }

    /// Every lane kernel at `count` states against the one-state algorithm, bit for bit;
    /// one state has an angle beyond the sine's reduction range (that lane goes through
    /// libm).
    fn lanes_equal_the_one_state_algorithm(
        run: impl Fn(&Model, LaneKernel, [&[f64]; 3], [&mut [f64]; 3], usize),
    ) {
        let model = chain();
        let mut rng = SplitMix64::new(5);
        let kernels = [
            LaneKernel::MassMatrix,
            LaneKernel::NonlinearEffects,
            LaneKernel::GravityTorque,
            LaneKernel::InverseDynamics,
            LaneKernel::PathCoefficients,
        ];
        for kernel in kernels {
            let (win, wout) = (kernel.input_widths(&model), kernel.output_widths(&model));
            for count in [1, 3, 4, 8, 13] {
                let mut x: [Vec<f64>; 3] = std::array::from_fn(|k| {
                    (0..count * win[k])
                        .map(|_| (1.0 + k as f64) * (2.0 * rng.uniform() - 1.0))
                        .collect()
                });
                x[0][(count - 1) * win[0]] = 3e5;
                let mut out: [Vec<f64>; 3] = std::array::from_fn(|k| vec![0.0; count * wout[k]]);
                let [y0, y1, y2] = &mut out;
                run(&model, kernel, [&x[0], &x[1], &x[2]], [y0, y1, y2], count);
                let mut work = Work::<f64>::new(&model);
                for s in 0..count {
                    let at = |k: usize| &x[k][s * win[k]..(s + 1) * win[k]];
                    let mut one: [Vec<f64>; 3] = std::array::from_fn(|k| vec![0.0; wout[k]]);
                    let [o0, o1, o2] = &mut one;
                    // The one-state algorithm (which one each kernel is: `tests/batch.rs`,
                    // against the one-state trait methods).
                    kernel
                        .apply(&model, &mut work, [at(0), at(1), at(2)], [o0, o1, o2])
                        .unwrap();
                    for k in 0..3 {
                        let lane = &out[k][s * wout[k]..(s + 1) * wout[k]];
                        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                        assert_eq!(
                            bits(lane),
                            bits(&one[k]),
                            "{kernel:?}, {count} states, state {s}, output {k}"
                        );
                    }
                }
            }
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn four_lanes_equal_the_one_state_algorithm() {
        if crate::scalar::x86_level() == crate::scalar::X86Level::Baseline {
            return;
        }
        lanes_equal_the_one_state_algorithm(|model, kernel, inputs, outputs, count| {
            let mut s = LaneScratch::<crate::lanes::F64x4>::new(model);
            // SAFETY: AVX2 and FMA checked above.
            unsafe { run_avx2(&mut s, model, kernel, inputs, outputs, count) }
        });
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn eight_lanes_equal_the_one_state_algorithm() {
        if crate::scalar::x86_level() != crate::scalar::X86Level::Avx512 {
            return;
        }
        lanes_equal_the_one_state_algorithm(|model, kernel, inputs, outputs, count| {
            let mut s = LaneScratch::<crate::lanes::F64x8>::new(model);
            // SAFETY: AVX-512 checked above.
            unsafe { run_avx512(&mut s, model, kernel, inputs, outputs, count) }
        });
    }
}
