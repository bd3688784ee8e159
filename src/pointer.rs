//! The textbook pointer quadtree.
