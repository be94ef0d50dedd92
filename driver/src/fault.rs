//! A seeded fault injector that wraps any [`Transport`]: drops, duplicates
//! and corrupts written bytes, splits writes and reads, and delays chunks.
//! Modelled on smoltcp's `phy::FaultInjector`; the caller hands in the
//! generator, so a run is reproducible from its seed.

use heapless::Deque;
use rand_core::Rng;

use crate::transport::Transport;

/// Fault probabilities, each in `[0, 1]` (values outside are clamped).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FaultConfig {
    /// Chance that a written byte is lost.
    pub drop: f32,
    /// Chance that a written byte is sent twice.
    pub duplicate: f32,
    /// Chance that a written byte has one random bit flipped.
    pub corrupt: f32,
    /// Chance that a write or read is cut short at a random point.
    pub split: f32,
    /// Chance that a write's bytes are held back before going on.
    pub delay: f32,
    /// Longest hold-back of a delayed write, µs.
    pub max_delay_us: u32,
}

/// What the injector did so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FaultStats {
    /// Bytes dropped.
    pub dropped: u64,
    /// Bytes duplicated.
    pub duplicated: u64,
    /// Bytes corrupted.
    pub corrupted: u64,
    /// Writes or reads cut short.
    pub splits: u64,
    /// Writes delayed.
    pub delayed: u64,
}

/// Wraps `T`, injecting faults from `R` on the bytes written through it
/// (and splitting reads). Holds up to `Q` bytes in flight for delays:
/// `Q · 16` bytes of queue (byte plus release time) on 64-bit targets.
pub struct FaultInjector<T, R, const Q: usize = 256> {
    inner: T,
    rng: R,
    cfg: FaultConfig,
    queue: Deque<(u8, u64), Q>,
    now_us: u64,
    stats: FaultStats,
}

fn threshold(p: f32) -> u64 {
    let p = if p.is_finite() {
        p.clamp(0.0, 1.0)
    } else {
        0.0
    };
    (f64::from(p) * 4_294_967_296.0) as u64
}

impl<T: Transport, R: Rng, const Q: usize> FaultInjector<T, R, Q> {
    /// Wraps `inner`, drawing faults from `rng`.
    pub fn new(inner: T, rng: R, cfg: FaultConfig) -> Self {
        Self {
            inner,
            rng,
            cfg,
            queue: Deque::new(),
            now_us: 0,
            stats: FaultStats::default(),
        }
    }

    /// Counts of the faults injected so far.
    pub fn stats(&self) -> FaultStats {
        self.stats
    }

    /// The wrapped transport.
    pub fn inner(&mut self) -> &mut T {
        &mut self.inner
    }

    /// Bytes accepted but not yet passed on (held for a delay or refused by the inner transport).
    pub fn in_flight(&self) -> usize {
        self.queue.len()
    }

    // No draw for a zero chance: the generator's stream then depends only on
    // the faults asked for (reads, whose count may vary with OS timing, draw
    // only when `split` is set).
    fn chance(&mut self, p: f32) -> bool {
        let t = threshold(p);
        t > 0 && u64::from(self.rng.next_u32()) < t
    }

    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.rng.next_u32() as usize) % n
        }
    }

    fn flush(&mut self) -> Result<(), T::Error> {
        let mut chunk = [0u8; 64];
        loop {
            let mut k = 0;
            for &(b, at) in self.queue.iter() {
                if at > self.now_us || k == chunk.len() {
                    break;
                }
                chunk[k] = b;
                k += 1;
            }
            if k == 0 {
                return Ok(());
            }
            let w = self.inner.write(&chunk[..k])?;
            for _ in 0..w {
                self.queue.pop_front();
            }
            if w < k {
                return Ok(());
            }
        }
    }
}

impl<T: Transport, R: Rng, const Q: usize> Transport for FaultInjector<T, R, Q> {
    type Error = T::Error;

    fn write(&mut self, buf: &[u8]) -> Result<usize, Self::Error> {
        let mut n = buf.len();
        if n > 1 && self.chance(self.cfg.split) {
            n = 1 + self.below(n - 1);
            self.stats.splits += 1;
        }
        let release = if self.chance(self.cfg.delay) && self.cfg.max_delay_us > 0 {
            self.stats.delayed += 1;
            self.now_us
                .saturating_add(1 + self.below(self.cfg.max_delay_us as usize) as u64)
        } else {
            self.now_us
        };
        // Bytes stay in order: nothing is released before the byte ahead of it.
        let release = self
            .queue
            .back()
            .map_or(release, |&(_, at)| at.max(release));
        let mut accepted = 0;
        for &b in &buf[..n] {
            if self.queue.len() + 2 > Q {
                break;
            }
            accepted += 1;
            if self.chance(self.cfg.drop) {
                self.stats.dropped += 1;
                continue;
            }
            let mut b = b;
            if self.chance(self.cfg.corrupt) {
                b ^= 1 << self.below(8);
                self.stats.corrupted += 1;
            }
            let _ = self.queue.push_back((b, release));
            if self.chance(self.cfg.duplicate) {
                let _ = self.queue.push_back((b, release));
                self.stats.duplicated += 1;
            }
        }
        self.flush()?;
        Ok(accepted)
    }

    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error> {
        let mut n = buf.len();
        if n > 1 && self.chance(self.cfg.split) {
            n = 1 + self.below(n - 1);
            self.stats.splits += 1;
        }
        self.inner.read(&mut buf[..n])
    }

    fn advance(&mut self, now_us: u64) {
        self.now_us = now_us;
        self.inner.advance(now_us);
        // An error here resurfaces on the next write.
        let _ = self.flush();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transport::Duplex;
    use rand_xoshiro::Xoshiro256PlusPlus;
    use rand_xoshiro::rand_core::SeedableRng;

    fn run(cfg: FaultConfig, seed: u64) -> (heapless::Vec<u8, 4096>, FaultStats) {
        let d: Duplex<8192> = Duplex::new();
        let (a, mut b) = d.ends();
        let mut f: FaultInjector<_, _, 256> =
            FaultInjector::new(a, Xoshiro256PlusPlus::seed_from_u64(seed), cfg);
        let data: [u8; 200] = core::array::from_fn(|i| i as u8);
        let mut t = 0;
        for _ in 0..10 {
            let mut off = 0;
            while off < data.len() {
                f.advance(t);
                off += f.write(&data[off..]).unwrap();
                t += 10;
            }
        }
        f.advance(u64::MAX / 2);
        let mut out = heapless::Vec::new();
        let mut buf = [0u8; 64];
        loop {
            let n = b.read(&mut buf).unwrap();
            if n == 0 {
                break;
            }
            out.extend_from_slice(&buf[..n]).unwrap();
        }
        (out, f.stats())
    }

    #[test]
    fn no_faults_passes_everything_in_order() {
        let (out, s) = run(FaultConfig::default(), 1);
        assert_eq!(out.len(), 2000);
        assert!(out.iter().enumerate().all(|(i, &b)| b == (i % 200) as u8));
        assert_eq!(s, FaultStats::default());
    }

    #[test]
    fn drop_rate_is_near_the_configured_chance_and_reproducible() {
        let cfg = FaultConfig {
            drop: 0.05,
            corrupt: 0.01,
            split: 0.3,
            delay: 0.2,
            max_delay_us: 500,
            ..Default::default()
        };
        let (out1, s1) = run(cfg, 7);
        let (out2, s2) = run(cfg, 7);
        assert_eq!(out1, out2);
        assert_eq!(s1, s2);
        assert!((50..=160).contains(&s1.dropped), "{s1:?}");
        assert_eq!(out1.len() as u64, 2000 - s1.dropped);
        assert!(
            s1.corrupted > 0 && s1.splits > 0 && s1.delayed > 0,
            "{s1:?}"
        );
    }
}
