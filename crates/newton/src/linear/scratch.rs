//! The one scratch buffer of a linear solver's factorizations and solves.

use faer::dyn_stack::{MemBuffer, StackReq};

/// The scratch memory of every factorization and solve: one buffer, replaced by a larger one
/// only when a requirement grows (at set-up).
pub(super) struct Scratch {
    req: StackReq,
    /// The buffer, at least as large as every requirement given to [`grow`](Self::grow).
    pub(super) mem: MemBuffer,
}

impl Scratch {
    /// An empty buffer.
    pub(super) fn new() -> Self {
        Self {
            req: StackReq::EMPTY,
            mem: MemBuffer::new(StackReq::EMPTY),
        }
    }

    /// Makes room for `req` as well as for every earlier requirement.
    pub(super) fn grow(&mut self, req: StackReq) {
        let new_req = self.req.or(req);
        if new_req.size_bytes() > self.req.size_bytes()
            || new_req.align_bytes() > self.req.align_bytes()
        {
            self.mem = MemBuffer::new(new_req);
        }
        self.req = new_req;
    }
}
