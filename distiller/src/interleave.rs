//! Interleaving: training batches taken evenly across the datasets, round robin, skipping
//! empty ones.

/// The dataset of batch `step` among `nonempty` (indices of non-empty datasets).
pub fn dataset_of(step: u64, nonempty: &[usize]) -> usize {
    nonempty[(step % nonempty.len() as u64) as usize]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_dataset_gets_equally_many_batches() {
        let nonempty = [0, 1, 3];
        let mut counts = [0u32; 4];
        for step in 0..300 {
            counts[dataset_of(step, &nonempty)] += 1;
        }
        assert_eq!(counts, [100, 100, 0, 100]);
    }
}
