//! The reorder window: items that arrived ahead of order, kept until the
//! ones before them arrive (the role of smoltcp's `Assembler`, for whole
//! numbered items instead of byte ranges).

/// What [`ReorderWindow::insert`] did with an item.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Insert {
    /// Kept.
    Stored,
    /// An item was already kept at that place (the new one is dropped).
    Duplicate,
    /// Beyond the window's `N` places (dropped).
    OutOfWindow,
}

/// Up to `N` items that arrived ahead of the next expected one.
///
/// Places are counted from the next expected item: place 1 is the one after
/// it, place `N` the last kept. The expected item itself (place 0) never
/// goes in here; the caller takes it directly and then calls
/// [`advance`](Self::advance), which shifts every kept item one place
/// nearer and returns the one that is now expected, if it was kept.
///
/// Size: `N · size_of::<Option<T>>()` bytes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ReorderWindow<T, const N: usize> {
    /// `slots[i]` holds place `i + 1`.
    slots: [Option<T>; N],
}

impl<T: Copy, const N: usize> ReorderWindow<T, N> {
    /// An empty window.
    pub(crate) fn new() -> Self {
        Self { slots: [None; N] }
    }

    /// Keeps `item` at `place` (1 = the one after the next expected).
    pub(crate) fn insert(&mut self, place: usize, item: T) -> Insert {
        let Some(slot) = place.checked_sub(1).and_then(|i| self.slots.get_mut(i)) else {
            return Insert::OutOfWindow;
        };
        if slot.is_some() {
            return Insert::Duplicate;
        }
        *slot = Some(item);
        Insert::Stored
    }

    /// The expected item was taken: every kept item moves one place nearer,
    /// and the one that is now expected (place 1 before the call) is
    /// returned if it was kept.
    pub(crate) fn advance(&mut self) -> Option<T> {
        if N == 0 {
            return None;
        }
        let next = self.slots[0].take();
        self.slots.rotate_left(1);
        next
    }

    /// Forgets every kept item.
    pub(crate) fn clear(&mut self) {
        self.slots = [None; N];
    }

    /// Number of items kept.
    #[cfg(test)]
    pub(crate) fn len(&self) -> usize {
        self.slots.iter().filter(|s| s.is_some()).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Items 1..=n arriving in `order` (each numbered by its place from the
    /// first, 0 being the first expected) come out in order 0, 1, 2 …
    fn deliver(order: &[usize]) -> Vec<usize> {
        let mut w: ReorderWindow<usize, 8> = ReorderWindow::new();
        let mut expected = 0;
        let mut out = Vec::new();
        for &n in order {
            if n < expected {
                continue;
            }
            if n > expected {
                assert_ne!(w.insert(n - expected, n), Insert::OutOfWindow);
                continue;
            }
            out.push(n);
            expected += 1;
            while let Some(m) = w.advance() {
                out.push(m);
                expected += 1;
            }
        }
        assert_eq!(w.len(), 0);
        out
    }

    #[test]
    fn reorders_into_sequence() {
        let want: Vec<usize> = (0..6).collect();
        assert_eq!(deliver(&[0, 1, 2, 3, 4, 5]), want);
        assert_eq!(deliver(&[5, 4, 3, 2, 1, 0]), want);
        assert_eq!(deliver(&[1, 0, 3, 2, 5, 4]), want);
        assert_eq!(deliver(&[2, 4, 1, 0, 5, 3]), want);
        // Duplicates of kept or delivered items change nothing.
        assert_eq!(deliver(&[2, 2, 0, 0, 1, 2, 5, 3, 4, 4]), want);
    }

    #[test]
    fn places_and_edges() {
        let mut w: ReorderWindow<u8, 3> = ReorderWindow::new();
        assert_eq!(w.insert(0, 9), Insert::OutOfWindow);
        assert_eq!(w.insert(4, 9), Insert::OutOfWindow);
        assert_eq!(w.insert(3, 30), Insert::Stored);
        assert_eq!(w.insert(3, 31), Insert::Duplicate);
        assert_eq!(w.insert(1, 10), Insert::Stored);
        assert_eq!(w.len(), 2);
        // Expected taken: place 1 comes out, place 3 moves to 2.
        assert_eq!(w.advance(), Some(10));
        assert_eq!(w.advance(), None);
        assert_eq!(w.advance(), Some(30));
        assert_eq!(w.len(), 0);
        assert_eq!(w.insert(2, 7), Insert::Stored);
        w.clear();
        assert_eq!(w.len(), 0);
        assert_eq!(w.advance(), None);
        let mut empty: ReorderWindow<u8, 0> = ReorderWindow::new();
        assert_eq!(empty.insert(1, 1), Insert::OutOfWindow);
        assert_eq!(empty.advance(), None);
    }
}
