//! A fixed-capacity tree of configurations in flat arrays.

mod kdtree;

use kdtree::Points;

/// Index of a node in a [`Tree`].
pub type NodeId = u16;

/// Up to `N` configurations of dimension `D`, each with its parent and its
/// clearance, in flat arrays. A root is its own parent; a tree may have
/// several roots (RRT-Connect's goal tree roots every goal configuration).
///
/// [`Tree::nearest`] is exact: the node a scan of every node finds. From
/// 68 nodes on it searches k-d trees that the configurations are kept in
/// (5 bytes a node more than the coordinates); below, it scans.
///
/// Size: [`Tree::BYTES`] = `N·(4·D + 5 + 4 + 2)` bytes, `8·D` bytes for
/// each of 12 block boxes, and two words and a byte, rounded up to a word;
/// for the joint space (D = 6) 35 bytes a node and 576 bytes of boxes
/// (36 428 bytes for N = 1024 on a 32-bit target).
#[derive(Clone, Debug)]
pub struct Tree<const D: usize, const N: usize> {
    points: Points<D, N>,
    clearance: [f32; N],
    parent: [NodeId; N],
}

impl<const D: usize, const N: usize> Default for Tree<D, N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const D: usize, const N: usize> Tree<D, N> {
    /// Size of the tree in bytes.
    pub const BYTES: usize = core::mem::size_of::<Self>();

    const CAPACITY_FITS: () = assert!(
        N >= 1 && N <= NodeId::MAX as usize,
        "Tree capacity must be 1..=65535"
    );

    /// An empty tree.
    pub const fn new() -> Self {
        let () = Self::CAPACITY_FITS;
        Self {
            points: Points::new(),
            clearance: [0.0; N],
            parent: [0; N],
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// `true` when the tree has no node.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `true` when no node can be added.
    pub fn is_full(&self) -> bool {
        self.len() == N
    }

    /// Removes every node.
    pub fn clear(&mut self) {
        self.points.clear();
    }

    /// Adds a root; gives `q` back when full.
    pub fn add_root(&mut self, q: [f32; D], clearance: f32) -> Result<NodeId, [f32; D]> {
        let id = self.len() as NodeId;
        self.add(q, clearance, id)
    }

    /// Adds `q` under `parent`; gives `q` back when full or when `parent`
    /// is not a node (a root's parent is its own id, which it will receive).
    pub fn add(&mut self, q: [f32; D], clearance: f32, parent: NodeId) -> Result<NodeId, [f32; D]> {
        let id = self.len();
        if id == N || parent as usize > id {
            return Err(q);
        }
        self.clearance[id] = clearance;
        self.parent[id] = parent;
        self.points.push(q)
    }

    /// The configuration of node `id`.
    ///
    /// # Panics
    /// If `id` is not a node of this tree (ids come from this tree only).
    pub fn node(&self, id: NodeId) -> &[f32; D] {
        self.points.get(id)
    }

    /// The clearance recorded with node `id`, metres.
    pub fn clearance(&self, id: NodeId) -> f32 {
        self.clearance[..self.len()][id as usize]
    }

    /// The parent of node `id` (itself for a root).
    pub fn parent(&self, id: NodeId) -> NodeId {
        self.parent[..self.len()][id as usize]
    }

    /// The node nearest to `q` (Euclidean): of least
    /// [`distance_squared`](crate::space::distance_squared), the lowest id
    /// among equal ones, exactly the node a scan of every node in id order
    /// with a strict `<` gives; `None` for an empty tree, or when no
    /// squared distance is below `+∞` (a NaN in `q`).
    pub fn nearest(&self, q: &[f32; D]) -> Option<NodeId> {
        self.points.nearest(q)
    }

    /// [`Tree::nearest`] by that scan: the index's reference.
    #[cfg(test)]
    pub(crate) fn nearest_by_scan(&self, q: &[f32; D]) -> Option<NodeId> {
        let mut best = f32::INFINITY;
        let mut id = None;
        for i in 0..self.len() {
            let d = crate::space::distance_squared(self.node(i as NodeId), q);
            if d < best {
                best = d;
                id = Some(i as NodeId);
            }
        }
        id
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roots_are_their_own_parents_and_capacity_is_reported() {
        let mut t: Tree<2, 3> = Tree::new();
        let r = t.add_root([0.0, 0.0], 1.0).unwrap();
        assert_eq!(t.parent(r), r);
        let a = t.add([1.0, 0.0], 0.5, r).unwrap();
        let b = t.add_root([5.0, 5.0], 0.2).unwrap();
        assert_eq!(t.parent(b), b);
        assert_eq!(t.parent(a), r);
        assert!(t.is_full());
        assert_eq!(t.add([2.0, 2.0], 0.1, a), Err([2.0, 2.0]));
        assert_eq!(t.nearest(&[0.9, 0.2]), Some(a));
        assert_eq!(t.nearest(&[4.0, 4.0]), Some(b));
        let word = core::mem::size_of::<usize>();
        assert_eq!(
            Tree::<6, 1024>::BYTES,
            (1024 * 35 + 12 * 48 + 2 * word + 1).next_multiple_of(word)
        );
    }

    #[test]
    fn a_bad_parent_is_refused() {
        let mut t: Tree<1, 4> = Tree::new();
        assert!(t.add([0.0], 0.0, 3).is_err());
        assert!(Tree::<1, 4>::new().nearest(&[0.0]).is_none());
    }
}
