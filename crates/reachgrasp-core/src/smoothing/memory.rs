//! The memory matrix of thesis §3.3.2: for each pair of a path's original vertices, unknown,
//! infeasible or feasible, so a pair's straight segment is validated at most once per run.

/// Verdicts for vertex pairs (i < j) of one path, indexed by original vertex number.
pub struct MemoryMatrix {
    n: usize,
    /// 0 = not checked, 1 = infeasible, 2 = feasible; upper triangle, row-major.
    cells: Vec<u8>,
    misses: u64,
    hits: u64,
}

impl MemoryMatrix {
    /// An all-unknown matrix for a path of `n` vertices.
    pub fn new(n: usize) -> Self {
        Self { n, cells: vec![0; n * n.saturating_sub(1) / 2], misses: 0, hits: 0 }
    }

    pub(crate) fn index(&self, i: u32, j: u32) -> usize {
        let (i, j) = if i < j { (i as usize, j as usize) } else { (j as usize, i as usize) };
        debug_assert!(i < j && j < self.n);
        // Row i holds pairs (i, i+1..n): offset = i*n - i*(i+1)/2.
        i * self.n - i * (i + 1) / 2 + (j - i - 1)
    }

    /// The stored verdict for (i, j), or runs `check` once and stores it.
    pub fn get_or_check(&mut self, i: u32, j: u32, check: impl FnOnce() -> bool) -> bool {
        let k = self.index(i, j);
        match self.cells[k] {
            0 => {
                self.misses += 1;
                let ok = check();
                self.cells[k] = if ok { 2 } else { 1 };
                ok
            }
            c => {
                self.hits += 1;
                c == 2
            }
        }
    }

    /// Pairs validated (first look-ups).
    pub fn misses(&self) -> u64 {
        self.misses
    }

    /// Look-ups answered from memory.
    pub fn hits(&self) -> u64 {
        self.hits
    }
}
