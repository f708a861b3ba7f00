//! An ordered parallel hand-off: items `0..n` are worked on by every thread
//! of the current rayon pool, taken in order from a shared counter, and
//! their outputs are handed to one sink strictly in item order, by
//! whichever thread finishes the item the sink waits for (the others keep
//! working meanwhile). Finished outputs wait in a bounded reorder window,
//! so memory holds at most `window` finished outputs, the one being sunk
//! and one per thread in work.
//!
//! This replaces parallel waves with a barrier at each wave's end (each
//! wave waited for its slowest item, and the pool idled while the calling
//! thread sank the wave's outputs). What the sink sees, and in which order,
//! does not depend on the thread count.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex, MutexGuard, PoisonError};

/// Finished outputs not yet sunk.
struct Window<T> {
    /// The next item the sink takes.
    head: usize,
    /// `slots[k]`: the output of item `head + k`, once finished.
    slots: VecDeque<Option<T>>,
    /// A thread is running the sink.
    sinking: bool,
}

/// The state the threads share.
struct Shared<T> {
    window: Mutex<Window<T>>,
    /// Signalled when `head` moves or `stop` is set.
    moved: Condvar,
    /// No more items are taken (the sink said stop, or a thread panicked).
    stop: AtomicBool,
}

impl<T> Shared<T> {
    fn lock(&self) -> MutexGuard<'_, Window<T>> {
        // A poisoned lock means a thread panicked; the panic is re-raised
        // by the scope, and the window itself is still consistent.
        self.window.lock().unwrap_or_else(PoisonError::into_inner)
    }

    fn halt(&self) {
        self.stop.store(true, Ordering::SeqCst);
        // Taking the lock orders the store before any waiter's next check.
        drop(self.lock());
        self.moved.notify_all();
    }
}

/// Stops the others when a worker unwinds, so none waits forever for an
/// item that will never be finished.
struct HaltOnPanic<'a, T>(&'a Shared<T>);

impl<T> Drop for HaltOnPanic<'_, T> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.halt();
        }
    }
}

/// Runs `work(scratch, i)` for every `i` in `0..n` on the threads of the
/// current rayon pool (each thread with its own `init()` scratch) and
/// `sink(i, output)` for each in increasing `i`, one call at a time. The
/// sink returns `false` to stop: no item is started after that and the
/// sink is not called again. `window` (at least 1) bounds how far ahead
/// of the sink an item may be started.
pub fn for_each_ordered<T, S, I, W, K>(n: usize, window: usize, init: I, work: W, sink: K)
where
    T: Send,
    I: Fn() -> S + Sync,
    W: Fn(&mut S, usize) -> T + Sync,
    K: FnMut(usize, T) -> bool + Send,
{
    let window = window.max(1);
    let shared = Shared {
        window: Mutex::new(Window {
            head: 0,
            slots: VecDeque::with_capacity(window),
            sinking: false,
        }),
        moved: Condvar::new(),
        stop: AtomicBool::new(false),
    };
    let next = AtomicUsize::new(0);
    let sink = Mutex::new(sink);
    let worker = || {
        let _halt = HaltOnPanic(&shared);
        let mut scratch = init();
        loop {
            if shared.stop.load(Ordering::SeqCst) {
                return;
            }
            let i = next.fetch_add(1, Ordering::Relaxed);
            if i >= n {
                return;
            }
            {
                // Items before `i` are all taken, so the one the sink waits
                // for is in work by a thread that is not waiting here.
                let mut w = shared.lock();
                while i >= w.head + window && !shared.stop.load(Ordering::SeqCst) {
                    w = shared.moved.wait(w).unwrap_or_else(PoisonError::into_inner);
                }
            }
            if shared.stop.load(Ordering::SeqCst) {
                return;
            }
            let out = work(&mut scratch, i);
            let mut w = shared.lock();
            // `head <= i`: the head moves past `i` only once `i` is here.
            let k = i - w.head;
            if w.slots.len() <= k {
                w.slots.resize_with(k + 1, || None);
            }
            w.slots[k] = Some(out);
            if w.sinking {
                continue;
            }
            w.sinking = true;
            loop {
                if shared.stop.load(Ordering::SeqCst) {
                    break;
                }
                let out = match w.slots.front_mut().and_then(Option::take) {
                    Some(o) => o,
                    None => break,
                };
                w.slots.pop_front();
                let at = w.head;
                w.head += 1;
                drop(w);
                shared.moved.notify_all();
                let go_on = {
                    let mut s = sink.lock().unwrap_or_else(PoisonError::into_inner);
                    (*s)(at, out)
                };
                if !go_on {
                    shared.halt();
                }
                w = shared.lock();
            }
            w.sinking = false;
        }
    };
    let threads = rayon::current_num_threads().clamp(1, n.max(1));
    if threads == 1 {
        worker();
    } else {
        rayon::scope(|s| {
            for _ in 0..threads {
                s.spawn(|_| worker());
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicUsize;

    fn pool(threads: usize) -> rayon::ThreadPool {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    }

    /// Uneven work: some items take much longer than their neighbours.
    fn uneven(i: usize) -> u64 {
        let spins = if i % 7 == 3 { 200_000 } else { 2_000 };
        (0..spins as u64).fold(i as u64, |a, x| a.wrapping_mul(31).wrapping_add(x))
    }

    #[test]
    fn sink_sees_every_item_in_order_for_any_thread_count() {
        let expect: Vec<(usize, u64)> = (0..200).map(|i| (i, uneven(i))).collect();
        for threads in [1, 2, 3, 5] {
            for window in [1, 2, 16] {
                let mut got = Vec::new();
                pool(threads).install(|| {
                    for_each_ordered(
                        200,
                        window,
                        || (),
                        |_, i| uneven(i),
                        |i, v| {
                            got.push((i, v));
                            true
                        },
                    )
                });
                assert_eq!(got, expect, "{threads} threads, window {window}");
            }
        }
    }

    #[test]
    fn no_item_starts_more_than_a_window_ahead_of_the_sink() {
        for threads in [2, 4] {
            let sunk = AtomicUsize::new(0);
            let worst = AtomicUsize::new(0);
            pool(threads).install(|| {
                for_each_ordered(
                    300,
                    3,
                    || (),
                    |_, i| {
                        let ahead = i - sunk.load(Ordering::SeqCst);
                        worst.fetch_max(ahead, Ordering::SeqCst);
                        uneven(i)
                    },
                    |i, _| {
                        sunk.store(i + 1, Ordering::SeqCst);
                        true
                    },
                )
            });
            // Item `i` starts once item `i - 3` is taken for the sink (the
            // sink may not have recorded it yet: at most 3 ahead).
            assert!(worst.load(Ordering::SeqCst) <= 3, "{threads} threads");
        }
    }

    #[test]
    fn a_stop_from_the_sink_ends_the_run() {
        for threads in [1, 2, 4] {
            let started = AtomicUsize::new(0);
            let mut got = Vec::new();
            pool(threads).install(|| {
                for_each_ordered(
                    10_000,
                    4,
                    || (),
                    |_, i| {
                        started.fetch_add(1, Ordering::SeqCst);
                        uneven(i)
                    },
                    |i, _| {
                        got.push(i);
                        i < 10
                    },
                )
            });
            assert_eq!(got, (0..=10).collect::<Vec<_>>(), "{threads} threads");
            // At most the window and one per thread past the stop.
            assert!(started.load(Ordering::SeqCst) <= 11 + 4 + threads);
        }
    }

    #[test]
    fn a_panicking_item_panics_the_caller_instead_of_hanging() {
        let r = std::panic::catch_unwind(|| {
            pool(3).install(|| {
                for_each_ordered(
                    100,
                    2,
                    || (),
                    |_, i| {
                        assert!(i != 5, "item 5");
                        uneven(i)
                    },
                    |_, _| true,
                )
            })
        });
        assert!(r.is_err());
    }

    #[test]
    fn nothing_to_do() {
        let mut calls = 0;
        for_each_ordered(
            0,
            4,
            || (),
            |_, i| i,
            |_, _| {
                calls += 1;
                true
            },
        );
        assert_eq!(calls, 0);
    }
}
