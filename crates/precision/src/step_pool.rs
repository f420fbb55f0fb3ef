//! The rayon pool timed runs step in, so the spring kernels split their work as they do under
//! `timestep run`.

/// The rayon pool the table's runs step in (feature `parallel`): the current one, or, called
/// outside any, one of rayon's default size (one thread per core, or `RAYON_NUM_THREADS`), as
/// `timestep run` makes. The spring kernels split their work only inside a pool, and the bits
/// do not depend on its size.
pub(crate) struct StepPool {
    #[cfg(feature = "parallel")]
    own: Option<rayon::ThreadPool>,
}

impl StepPool {
    /// The pool: the current one, else a new one of the default size.
    pub(crate) fn new() -> Self {
        Self {
            // A pool that cannot be built leaves the runs on this thread (one thread).
            #[cfg(feature = "parallel")]
            own: rayon::current_thread_index()
                .is_none()
                .then(|| rayon::ThreadPoolBuilder::new().build().ok())
                .flatten(),
        }
    }

    /// `run` inside the pool.
    pub(crate) fn install<T: Send>(&self, run: impl FnOnce() -> T + Send) -> T {
        #[cfg(feature = "parallel")]
        if let Some(pool) = &self.own {
            return pool.install(run);
        }
        run()
    }
}
