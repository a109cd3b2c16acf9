//! The columns' order (`ViewColumns::new`): point indices by ascending key, a radix sort.

/// The indices of `keys` in ascending order of key, equal keys in ascending index: a stable
/// least-significant-digit radix sort of (key, index) pairs on the keys' upper four bytes, a
/// byte a pass (the four histograms in one read of the keys; a pass whose byte is the same in
/// every key skipped), then each run of equal upper halves sorted by the whole pair. Keys of
/// distinct y agree in their upper half (sign, exponent and 20 bits of mantissa) only within
/// about one millionth of y, so those runs are nearly always single pairs.
pub(super) fn order_by_key(keys: &[u64]) -> Vec<u32> {
    const PASSES: [u32; 4] = [32, 40, 48, 56];
    let mut counts = [[0usize; 256]; 4];
    for &key in keys {
        for (count, shift) in counts.iter_mut().zip(PASSES) {
            count[(key >> shift) as usize & 255] += 1;
        }
    }
    let mut order: Vec<(u64, u32)> = keys.iter().zip(0..).map(|(&key, i)| (key, i)).collect();
    let mut next = vec![(0u64, 0u32); keys.len()];
    for (start, shift) in counts.iter_mut().zip(PASSES) {
        if start.contains(&keys.len()) {
            continue;
        }
        let mut sum = 0;
        for c in start.iter_mut() {
            (*c, sum) = (sum, sum + *c);
        }
        for &(key, i) in &order {
            let d = (key >> shift) as usize & 255;
            next[start[d]] = (key, i);
            start[d] += 1;
        }
        std::mem::swap(&mut order, &mut next);
    }
    for run in order.chunk_by_mut(|a, b| a.0 >> 32 == b.0 >> 32) {
        if run.len() > 1 {
            run.sort_unstable();
        }
    }
    order.into_iter().map(|(_, i)| i).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn radix_order_is_the_sorted_order() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        // Few distinct high bytes (skipped passes), ties, and the extremes.
        let mut keys: Vec<u64> = (0..5000)
            .map(|_| (1 << 63) | rng.random_range(0..1u64 << 20) << 3)
            .collect();
        keys.extend([0, u64::MAX, 1 << 63, 0, u64::MAX]);
        // Runs of equal upper halves, with ties, among others; and keys all distinct.
        let runs: Vec<u64> = (0..5000)
            .map(|_| rng.random_range(0..200u64) << 32 | rng.random_range(0..4u64) << 5)
            .collect();
        let distinct: Vec<u64> = (0..5000).map(|_| rng.random()).collect();
        for keys in [keys, runs, distinct] {
            let mut expected: Vec<u32> = (0..keys.len() as u32).collect();
            expected.sort_by_key(|&i| (keys[i as usize], i));
            assert_eq!(order_by_key(&keys), expected);
        }
        assert_eq!(order_by_key(&[]), Vec::<u32>::new());
    }
}
