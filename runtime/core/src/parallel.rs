//! Batches of many states split across threads: [`split_across_threads`] halves a batch
//! (its argument and output slices together, at a multiple of [`SPLIT_ALIGNMENT`] states so
//! every part keeps its SIMD lanes full) with `rayon::join` into about two parts per thread
//! of at least [`MIN_STATES_PER_THREAD`] states, and runs a single-threaded batch on each. What a
//! generated `{kernel}_batch_parallel` calls around its `{kernel}_batch`.

/// Below this many states a part is not split further: a `rayon::join` costs about a
/// microsecond, a state of a batch kernel tens of nanoseconds.
pub const MIN_STATES_PER_THREAD: usize = 256;

/// Split points are multiples of this many states (the widest lanes, `F64x8`).
pub const SPLIT_ALIGNMENT: usize = 8;

/// Slices of states (one entry per state) that split together at a state index: a
/// slice, or a tuple of up to six of them (the arguments and outputs of one batch).
pub trait States: Send + Sized {
    /// The number of states (of the first slice).
    fn states(&self) -> usize;
    /// The first `mid` states and the rest.
    fn split_states(self, mid: usize) -> (Self, Self);
}

impl<T: Sync> States for &[T] {
    fn states(&self) -> usize {
        self.len()
    }
    fn split_states(self, mid: usize) -> (Self, Self) {
        self.split_at(mid)
    }
}

impl<T: Send> States for &mut [T] {
    fn states(&self) -> usize {
        self.len()
    }
    fn split_states(self, mid: usize) -> (Self, Self) {
        self.split_at_mut(mid)
    }
}

macro_rules! tuple_states {
    ($first:ident $(, $rest:ident)*) => {
        impl<$first: States $(, $rest: States)*> States for ($first, $($rest,)*) {
            fn states(&self) -> usize {
                self.0.states()
            }
            #[allow(non_snake_case)]
            fn split_states(self, mid: usize) -> (Self, Self) {
                let ($first, $($rest,)*) = self;
                let $first = $first.split_states(mid);
                $(let $rest = $rest.split_states(mid);)*
                (($first.0, $($rest.0,)*), ($first.1, $($rest.1,)*))
            }
        }
    };
}

tuple_states!(A);
tuple_states!(A, B);
tuple_states!(A, B, C);
tuple_states!(A, B, C, D);
tuple_states!(A, B, C, D, E);
tuple_states!(A, B, C, D, E, F);

/// `batch` on parts of `states` in parallel (rayon's global pool): halved at multiples of
/// [`SPLIT_ALIGNMENT`] states while a part has more than `count / (2 · threads)` and more
/// than [`MIN_STATES_PER_THREAD`] states. Every
/// slice of the tuple must have the same number of states (the generated callers assert
/// it). A batch of at most `MIN_STATES_PER_THREAD` states runs on the calling thread.
pub fn split_across_threads<S: States>(states: S, batch: &(impl Fn(S) + Sync)) {
    // Two parts per thread at most: enough to even out uneven threads, few joins.
    let part = states
        .states()
        .div_ceil(2 * rayon::current_num_threads())
        .max(MIN_STATES_PER_THREAD);
    split_into_parts(states, part, batch);
}

fn split_into_parts<S: States>(states: S, part: usize, batch: &(impl Fn(S) + Sync)) {
    let count = states.states();
    if count <= part {
        batch(states);
        return;
    }
    let mid = (count / 2).next_multiple_of(SPLIT_ALIGNMENT).min(count);
    let (first, rest) = states.split_states(mid);
    rayon::join(
        || split_into_parts(first, part, batch),
        || split_into_parts(rest, part, batch),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_state_is_computed_once_from_its_own_inputs() {
        for count in [0, 1, 255, 256, 257, 1000, 4099] {
            let x: Vec<[f64; 2]> = (0..count).map(|i| [i as f64, 1.0]).collect();
            let base = x.as_ptr() as usize;
            let mut y = vec![[0.0; 1]; count];
            let mut z = vec![0.0; count];
            let parts = std::sync::atomic::AtomicUsize::new(0);
            split_across_threads((&x[..], &mut y[..], &mut z[..]), &|(x, y, z): (
                &[[f64; 2]],
                &mut [[f64; 1]],
                &mut [f64],
            )| {
                assert!(x.len() == y.len() && y.len() == z.len());
                let start = (x.as_ptr() as usize - base) / std::mem::size_of::<[f64; 2]>();
                assert_eq!(start % SPLIT_ALIGNMENT, 0, "a part starts at state {start}");
                parts.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                for i in 0..x.len() {
                    y[i][0] += x[i][0] + x[i][1];
                    z[i] += 1.0;
                }
            });
            for i in 0..count {
                assert_eq!(y[i][0], i as f64 + 1.0, "state {i} of {count}");
                assert_eq!(z[i], 1.0, "state {i} of {count}");
            }
            let parts = parts.into_inner();
            if count > MIN_STATES_PER_THREAD {
                assert!(parts >= 2, "{count} states in {parts} parts");
            } else {
                assert_eq!(parts, 1);
            }
        }
    }
}
