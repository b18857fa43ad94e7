//! Where the graph's transients go in their blocks of memory (one for buffers, one or more
//! for images): each at the lowest aligned offset that overlaps no transient alive at the same
//! time, the largest first (greedy packing of intervals). Transients whose passes never
//! overlap share bytes. Pure: tested without a device.

/// A transient's needs: its memory requirements, and the positions in the graph's
/// order of the first and last pass that uses it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Need {
    pub size: u64,
    pub align: u64,
    /// The memory types it may go in (`memoryTypeBits`): a block holds only transients
    /// with a type in common.
    pub types: u32,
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

/// Where each transient goes when no block may exceed `max` bytes (one allocation's
/// limit) and a block's transients must have a memory type in common (colour and depth
/// images need not): in order, each joins the current block unless placing it there would
/// make the block larger than `max` or leave no common type, else it starts the next. Returns each one's block and offset in
/// it, and each block's size. One larger than `max` alone gets a block of its own (which
/// the device then refuses, naming the limit).
pub(super) fn place_in_blocks(needs: &[Need], max: u64) -> (Vec<usize>, Vec<u64>, Vec<u64>) {
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut current: Vec<usize> = Vec::new();
    for i in 0..needs.len() {
        current.push(i);
        let with: Vec<Need> = current.iter().map(|&k| needs[k]).collect();
        let types = with.iter().fold(u32::MAX, |t, n| t & n.types);
        if current.len() > 1 && (types == 0 || place(&with).1 > max) {
            current.pop();
            groups.push(std::mem::replace(&mut current, vec![i]));
        }
    }
    groups.extend((!current.is_empty()).then_some(current));
    let (mut block, mut offsets, mut sizes) = (vec![0; needs.len()], vec![0; needs.len()], Vec::new());
    for (b, group) in groups.iter().enumerate() {
        let (at, size) = place(&group.iter().map(|&k| needs[k]).collect::<Vec<_>>());
        for (&k, at) in group.iter().zip(at) {
            (block[k], offsets[k]) = (b, at);
        }
        sizes.push(size);
    }
    (block, offsets, sizes)
}

/// For each transient, the others whose bytes overlap its own (whatever their lifetimes):
/// in the same block (`blocks`), at overlapping `offsets`.
pub(super) fn sharing(needs: &[Need], blocks: &[usize], offsets: &[u64]) -> Vec<Vec<usize>> {
    let range = |i: usize| (offsets[i], offsets[i] + needs[i].size);
    let overlap = |i: usize, j: usize| blocks[i] == blocks[j] && range(i).0 < range(j).1 && range(j).0 < range(i).1;
    (0..needs.len()).map(|i| (0..needs.len()).filter(|&j| j != i && overlap(i, j)).collect()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn need(size: u64, first: usize, last: usize) -> Need {
        Need { size, align: 256, types: 0b11, first, last }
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
                    Need { size: 1 + next(5000), align: 1 << next(9), types: 1, first, last: first + next(4) as usize }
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
        assert_eq!(sharing(&needs, &[0; 3], &offsets), [vec![1], vec![0], vec![]]);
        // All alive at once: nothing shared.
        let (_, end) = place(&[need(4096, 0, 3), need(4096, 0, 3), need(1024, 0, 3)]);
        assert_eq!(end, 4096 * 2 + 1024);
    }

    /// Past one allocation's limit the transients go into several blocks, each within it;
    /// within a block they still share bytes, across blocks never.
    #[test]
    fn transients_past_one_allocation_go_into_blocks_within_the_limit() {
        // a (0-1) and b (2-3) never meet; c (0-3) meets both; d (0-3) too.
        let needs = [need(4096, 0, 1), need(4096, 2, 3), need(2048, 0, 3), need(4096, 0, 3)];
        let (blocks, _, sizes) = place_in_blocks(&needs, 1 << 20);
        assert_eq!((blocks, sizes), (vec![0; 4], vec![4096 + 2048 + 4096]), "one block where all fit");
        let (blocks, offsets2, sizes) = place_in_blocks(&needs, 6144);
        assert_eq!(blocks, [0, 0, 0, 1], "d would make the first block 10240 bytes");
        assert_eq!(sizes, [6144, 4096]);
        assert_eq!(offsets2[0], offsets2[1], "a and b still share bytes");
        let shares = sharing(&needs, &blocks, &offsets2);
        assert_eq!(shares[0], [1]);
        assert!(shares[3].is_empty(), "d at offset 0 of its own block overlaps nothing: {shares:?}");
        // One with no memory type in common with the block before starts the next.
        let apart = Need { types: 0b100, ..need(512, 0, 0) };
        let (blocks, _, _) = place_in_blocks(&[need(512, 0, 0), apart, need(512, 0, 0)], 1 << 20);
        assert_eq!(blocks, [0, 1, 2]);
        // One alone larger than the limit: a block of its own, past the limit.
        let (blocks, _, sizes) = place_in_blocks(&[need(512, 0, 0), need(8192, 0, 0), need(512, 0, 0)], 4096);
        assert_eq!((blocks, sizes), (vec![0, 1, 2], vec![512, 8192, 512]));
    }
}
