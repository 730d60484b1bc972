//! Property tests of the elevation parsers: random bytes and randomly mutated
//! valid files never panic, never allocate much more than the file implies,
//! and every grid they accept is finite and within the height limit.

use proptest::prelude::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use windsph::terrain::dem::{parse_asc, parse_hgt};
use windsph::terrain::MAX_ABS_HEIGHT_M;
use windsph::Dem;

/// Records the largest single allocation made on this thread while armed.
struct Largest;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static LARGEST: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Largest {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ARMED.try_with(|armed| {
            if armed.get() {
                LARGEST.with(|l| l.set(l.get().max(layout.size())));
            }
        });
        // SAFETY: forwarded unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOC: Largest = Largest;

/// Runs a parser and returns its result with the largest allocation it made.
fn measured(f: impl FnOnce() -> windsph::Result<Dem>) -> (windsph::Result<Dem>, usize) {
    LARGEST.with(|l| l.set(0));
    ARMED.with(|a| a.set(true));
    let out = f();
    ARMED.with(|a| a.set(false));
    (out, LARGEST.with(|l| l.get()))
}

/// What an accepted grid must be, and what a file of `len` bytes may cost:
/// an ASCII value takes at least two bytes and becomes one f32 (plus two
/// f32 of void-filling scratch), so no allocation may exceed 8 bytes per
/// file byte, plus a little for small files.
fn check(result: &windsph::Result<Dem>, largest: usize, len: usize) {
    assert!(
        largest <= 8 * len + 4096,
        "an allocation of {largest} bytes for a file of {len} bytes"
    );
    if let Ok(d) = result {
        assert_eq!(d.heights.len(), d.cols * d.rows);
        assert!(d
            .heights
            .iter()
            .all(|h| h.is_finite() && h.abs() <= MAX_ABS_HEIGHT_M));
    }
}

const VALID_ASC: &str =
    "ncols 4\nnrows 3\nxllcorner -84.41\nyllcorner 36.44\ncellsize 0.000833\nNODATA_value -9999\n\
    483 487 491 493\n475 -9999 489 490\n479 485 488 487\n";

fn mutate(base: &[u8], edits: &[(usize, u8, u8)]) -> Vec<u8> {
    let mut b = base.to_vec();
    for &(at, byte, op) in edits {
        if b.is_empty() {
            b.push(byte);
            continue;
        }
        let i = at % b.len();
        match op % 4 {
            0 => b[i] = byte,
            1 => b.insert(i, byte),
            2 => {
                b.remove(i);
            }
            // Digits are the interesting bytes: sizes grow or shrink.
            _ => b[i] = b'0' + byte % 10,
        }
    }
    b
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn asc_random_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        let (r, largest) = measured(|| parse_asc(&bytes, None));
        check(&r, largest, bytes.len());
    }

    #[test]
    fn asc_mutated_valid_files(edits in proptest::collection::vec((any::<usize>(), any::<u8>(), any::<u8>()), 1..8)) {
        let bytes = mutate(VALID_ASC.as_bytes(), &edits);
        let (r, largest) = measured(|| parse_asc(&bytes, None));
        check(&r, largest, bytes.len());
    }

    #[test]
    fn asc_random_headers(
        cols in prop_oneof![-3i64..20_000, any::<i64>()],
        rows in prop_oneof![-3i64..20_000, any::<i64>()],
        cell in prop_oneof![0.001f64..100.0, any::<f64>()],
        n in 0usize..64,
    ) {
        let text = format!(
            "ncols {cols}\nnrows {rows}\nxllcorner 0\nyllcorner 0\ncellsize {cell}\n{}",
            "7 ".repeat(n)
        );
        let (r, largest) = measured(|| parse_asc(text.as_bytes(), None));
        check(&r, largest, text.len());
        if let Ok(d) = &r {
            prop_assert_eq!(d.cols * d.rows, n);
        }
    }

    #[test]
    fn hgt_random_bytes_and_names(bytes in proptest::collection::vec(any::<u8>(), 0..256), name in "[NSEWnsew0-9.hgtHGT]{0,14}") {
        let (r, largest) = measured(|| parse_hgt(&bytes, &name));
        check(&r, largest, bytes.len());
        prop_assert!(r.is_err(), "no tile is this small");
    }
}

/// Whole SRTM tiles with random samples (voids and out-of-range values
/// among them): accepted tiles are finite, refused ones name a byte offset.
#[test]
fn hgt_random_tiles() {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    for round in 0..6 {
        let mut bytes = vec![0u8; 2 * 1201 * 1201];
        for pair in bytes.chunks_exact_mut(2) {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let v: i16 = match (state % 1000, round) {
                (0..=9, _) => i16::MIN,
                (10, 3..) => 20_000,
                _ => (state >> 20) as i16 % 9000,
            };
            pair.copy_from_slice(&v.to_be_bytes());
        }
        let (r, largest) = measured(|| parse_hgt(&bytes, "N36W085.hgt"));
        check(&r, largest, bytes.len());
        match (round, r) {
            (0..=2, Ok(d)) => assert_eq!((d.cols, d.rows), (1201, 1201)),
            (3.., Err(e)) => assert!(e.message.contains("byte offset"), "{}", e.message),
            (_, other) => panic!("round {round}: {:?}", other.map(|d| d.cols)),
        }
    }
}
