//! Exact trajectory tracking: the set of all controls that make `A q̈ = b` hold
//! (docs/theory.md §3: the exact-tracking paper's eq. 21, as corrected there).
//!
//! With `M q̈ = Q + Q_c`, `Q = τ_known − h`, `a = M⁻¹ Q` and a weighting `P` (symmetric
//! positive definite, default `P = M`: Gauss's principle) with Cholesky factor
//! `L Lᵀ = P`:
//!
//! ```text
//! B   = A M⁻¹ L
//! Q_c = L B⁺ (b − A a) + L (I − B⁺ B) z + N τ₀,     N = I − Aᵀ (A M⁻¹ Aᵀ)⁺ A M⁻¹
//! ```
//!
//! `z` (any n-vector) and `τ₀` (a torque-space secondary torque, e.g. [`Posture`]) cannot
//! disturb the tracked rows. The applied torque is `τ = τ_known + Q_c` (with `τ_known = 0`
//! it already compensates gravity and Coriolis). Every joint is actuated: the law has no
//! notion of passive joints.
//!
//! Numerics (real-time path, no allocation after construction): Cholesky of `M` (and of
//! `P`); `B⁺ = Bᵀ (B Bᵀ)⁺` through the m×m Gram matrix, factored by Cholesky when it is
//! well conditioned and by a symmetric eigendecomposition (Jacobi) otherwise, with a
//! relative rank tolerance on its eigenvalues — redundant rows are normal input;
//! inconsistent rows give the least-squares control and a non-zero [`TrackingLaw::residual`].
//! Optional damped least squares (`(B Bᵀ + λ² I)⁻¹`) near singular configurations. Inputs
//! are checked for NaN before any factorisation, and no output is NaN.
//!
//! Pieces: [`TrackingLaw`] with its [`TrackingOptions`] (`law.rs`; the Gram solve behind it
//! in `gram.rs`), the [`Posture`] objective (`posture.rs`), [`Tracker`] — one control step
//! over the runtime's traits, configured by [`TrackerOptions`] (`tracker.rs`) — and
//! [`consistent_state`] with the reference form [`constrained_acceleration_stacked`]
//! (`consistent.rs`).

mod consistent;
mod contact_tracker;
mod friction;
mod gram;
mod law;
mod posture;
mod tracker;
mod underactuated;

pub use consistent::{
    consistent_state, consistent_state_weighted, constrained_acceleration_stacked,
};
pub use contact_tracker::{ContactTracker, ContactTrackerOptions};
pub use friction::{FrictionMargin, MarginOutcome};
pub use law::{Secondary, TrackingLaw, TrackingOptions, Weighting};
pub use posture::Posture;
pub use tracker::{Baumgarte, Tracker, TrackerOptions};
pub use underactuated::{UnderactuatedLaw, UnderactuatedOptions};
