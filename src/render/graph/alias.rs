//! Where the graph's transients go in their block of memory (one for buffers, one for
//! images): each at the lowest aligned offset that overlaps no transient alive at the same
//! time, the largest first (greedy packing of intervals). Transients whose passes never
//! overlap share bytes. Pure: tested without a device.

/// A transient's needs: its memory requirements, and the positions in the graph's
/// order of the first and last pass that uses it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Need {
    pub size: u64,
    pub align: u64,
    pub first: usize,
    pub last: usize,
}

impl Need {
    fn alive_with(&self, o: &Need) -> bool {
        self.first <= o.last && o.first <= self.last
    }
}

fn align_up(at: u64, align: u64) -> u64 {
    at.div_ceil(align.max(1)) * align.max(1)
}

/// Each buffer's offset, and the size of the block that holds them all.
pub(super) fn place(needs: &[Need]) -> (Vec<u64>, u64) {
    let mut by_size: Vec<usize> = (0..needs.len()).collect();
    by_size.sort_by_key(|&i| (std::cmp::Reverse(needs[i].size), i));
    let mut offsets = vec![0; needs.len()];
    let mut placed: Vec<usize> = Vec::new();
    let mut end = 0;
    for i in by_size {
        let n = &needs[i];
        let mut taken: Vec<(u64, u64)> =
            placed.iter().filter(|&&j| needs[j].alive_with(n)).map(|&j| (offsets[j], offsets[j] + needs[j].size)).collect();
        taken.sort_unstable();
        let mut at = 0;
        for (start, stop) in taken {
            if align_up(at, n.align) + n.size <= start {
                break;
            }
            at = at.max(stop);
        }
        offsets[i] = align_up(at, n.align);
        end = end.max(offsets[i] + n.size);
        placed.push(i);
    }
    (offsets, end)
}

/// For each buffer, the others whose bytes overlap its own (whatever their lifetimes).
pub(super) fn sharing(needs: &[Need], offsets: &[u64]) -> Vec<Vec<usize>> {
    let range = |i: usize| (offsets[i], offsets[i] + needs[i].size);
    (0..needs.len()).map(|i| (0..needs.len()).filter(|&j| j != i && range(i).0 < range(j).1 && range(j).0 < range(i).1).collect()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn need(size: u64, first: usize, last: usize) -> Need {
        Need { size, align: 256, first, last }
    }

    /// Whatever the order, no two buffers alive together share a byte, every offset is
    /// aligned, and the block holds them all.
    #[test]
    fn buffers_alive_together_never_share_bytes() {
        // A deterministic spread of sizes and lifetimes (a linear congruential sequence).
        let mut x: u64 = 12345;
        let mut next = |m: u64| {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (x >> 33) % m
        };
        for _ in 0..200 {
            let needs: Vec<Need> = (0..1 + next(12))
                .map(|_| {
                    let first = next(10) as usize;
                    Need { size: 1 + next(5000), align: 1 << next(9), first, last: first + next(4) as usize }
                })
                .collect();
            let (offsets, end) = place(&needs);
            for (i, a) in needs.iter().enumerate() {
                assert_eq!(offsets[i] % a.align, 0, "{needs:?}");
                assert!(offsets[i] + a.size <= end);
                for (j, b) in needs.iter().enumerate().skip(i + 1) {
                    let apart = offsets[i] + a.size <= offsets[j] || offsets[j] + b.size <= offsets[i];
                    assert!(!a.alive_with(b) || apart, "{i} and {j} overlap in time and memory: {needs:?} {offsets:?}");
                }
            }
        }
    }

    #[test]
    fn buffers_one_after_another_share_their_memory() {
        // a (passes 0-1), b (2-3), c (1-2): a and b never meet, c meets both.
        let needs = [need(4096, 0, 1), need(4096, 2, 3), need(1024, 1, 2)];
        let (offsets, end) = place(&needs);
        assert_eq!(offsets[0], offsets[1], "a and b take the same bytes");
        assert_eq!(end, 4096 + 1024);
        assert_eq!(sharing(&needs, &offsets), [vec![1], vec![0], vec![]]);
        // All alive at once: nothing shared.
        let (_, end) = place(&[need(4096, 0, 3), need(4096, 0, 3), need(1024, 0, 3)]);
        assert_eq!(end, 4096 * 2 + 1024);
    }
}
