//! A point in every step where a run may give way to more urgent work of the program running it.
//!
//! A program that makes runs in the background (an explorer's sweep beside its window) can ask
//! them to pause while its foreground needs the machine: it sets a hook on each thread that makes
//! such runs ([`set_give_way`]), and every step of the integrator on that thread calls the hook
//! before it starts ([`give_way`]). The hook blocks for as long as it likes; the run then goes on
//! exactly as it would have (the hook sees nothing of the run and changes nothing of it). A
//! thread without a hook pays one thread-local read a step.

use std::cell::Cell;

thread_local! {
    static HOOK: Cell<Option<fn()>> = const { Cell::new(None) };
}

/// Sets (or with `None` clears) the hook every integrator step on the calling thread calls first.
pub fn set_give_way(hook: Option<fn()>) {
    HOOK.with(|h| h.set(hook));
}

/// Calls the calling thread's hook, if it has one.
#[inline]
pub(crate) fn give_way() {
    if let Some(hook) = HOOK.with(Cell::get) {
        hook();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    static CALLS: AtomicUsize = AtomicUsize::new(0);

    fn count() {
        CALLS.fetch_add(1, Ordering::Relaxed);
    }

    #[test]
    fn a_hook_is_called_on_its_own_thread_only_until_cleared() {
        set_give_way(Some(count));
        give_way();
        give_way();
        std::thread::spawn(give_way)
            .join()
            .expect("the other thread ends");
        set_give_way(None);
        give_way();
        assert_eq!(CALLS.load(Ordering::Relaxed), 2);
    }
}
