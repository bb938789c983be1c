// RangeTree<Value>: the range-tree database of Section III.B, which narrows a
// query object down to the stored objects with a similar number of SIFT
// features before any descriptor is compared.
//
//   RangeTree<ObjectRef> index;
//   index.Insert(object.sift_count, ref);
//   // A query object with 30 SIFT features: candidates have 20..40 (Fig. 2).
//   index.ForEachInRange(20, 40, [&](int sift_count, std::span<const ObjectRef> refs) {
//     for (const ObjectRef& candidate : refs) Match(query, candidate);
//   });
//   index.Remove(object.sift_count, ref);
//
// Thread-compatible: the caller serialises writers (Insert, Remove, Clear,
// assignment) against all other calls; concurrent const calls are safe.
#pragma once

#include <algorithm>
#include <cassert>
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/status.h"

namespace placerec {

// "A balanced binary search tree where the data are sorted in the leaf nodes
// and these leaf nodes are linked in sorted order by use of a doubly linked
// list. The non-leaf nodes contain midrange values that enable discriminating
// between the left and right subtrees" (Section III.B, after [15]). A range
// search for [lo, hi] descends once to the first leaf with key >= lo and then
// follows the list until a key exceeds hi: O(log2 N + F) for N distinct keys
// and F leaves found. Fig. 2 is the motivating query: an object with 30 SIFT
// features looks for the stored objects with 20..40.
//
// Concretely a leaf-oriented AVL tree. Every inner node has exactly two
// children and holds a split, the largest key in its left subtree (keys <=
// split go left); that choice means a rotation never changes a split, because
// each split belongs to the gap between two neighbouring leaves and rotations
// keep the leaf order. There is one leaf per distinct key, holding every value
// inserted with that key in insertion order, so the tree stays as small as the
// key range (a few hundred SIFT counts) however many objects are stored.
//
// Costs: Insert O(log N) amortised; Remove O(log N + D) where D is the number
// of values under that key (it scans them for an equal one); ForEachInRange
// O(log N + F). The visitor must not modify the tree. Moves are cheap; copies
// are deep and come out perfectly balanced.
template <typename Value>
class RangeTree {
 public:
  RangeTree() = default;
  RangeTree(const RangeTree& other) { CopyFrom(other); }
  RangeTree(RangeTree&& other) noexcept { StealFrom(other); }
  RangeTree& operator=(const RangeTree& other) {
    if (this != &other) *this = RangeTree(other);
    return *this;
  }
  RangeTree& operator=(RangeTree&& other) noexcept {
    if (this != &other) {
      Clear();
      StealFrom(other);
    }
    return *this;
  }
  ~RangeTree() = default;

  // Adds `value` under `key`; a new key gets its own leaf and the tree is
  // rebalanced, an existing key appends to its leaf.
  void Insert(int key, Value value) {
    if (root_ == nullptr) {
      root_ = MakeLeaf(key, std::move(value));
      head_ = tail_ = root_.get();
      ++leaf_count_;
    } else if (Node* leaf = FindLeaf(key); leaf->key == key) {
      leaf->values.push_back(std::move(value));
    } else {
      SplitLeaf(leaf, MakeLeaf(key, std::move(value)));
      ++leaf_count_;
    }
    ++size_;
  }

  // Removes one value equal to `value` under `key`; false if there is none.
  // A leaf left empty is unlinked and the tree rebalanced.
  bool Remove(int key, const Value& value) {
    if (root_ == nullptr) return false;
    Node* leaf = FindLeaf(key);
    if (leaf->key != key) return false;
    auto it = std::find(leaf->values.begin(), leaf->values.end(), value);
    if (it == leaf->values.end()) return false;
    leaf->values.erase(it);  // erase, not swap-and-pop: keeps insertion order
    --size_;
    if (leaf->values.empty()) RemoveLeaf(leaf);
    return true;
  }

  // Calls visit(int key, std::span<const Value> values) for every key in
  // [lo, hi], ascending. Nothing is visited when lo > hi.
  template <typename Visit>
  void ForEachInRange(int lo, int hi, Visit&& visit) const {
    if (lo > hi || root_ == nullptr) return;
    // The paper's "B node": here the leaf with the smallest key >= lo.
    const Node* leaf = FindLeaf(lo);
    if (leaf->key < lo) return;  // only the last leaf can be smaller: lo is past every key
    for (; leaf != nullptr && leaf->key <= hi; leaf = leaf->next) {
      visit(leaf->key, std::span<const Value>(leaf->values));
    }
  }

  std::size_t size() const { return size_; }
  std::size_t leaf_count() const { return leaf_count_; }
  // Nodes on the longest root-to-leaf path: 0 when empty, 1 for a lone leaf.
  int height() const { return root_ == nullptr ? 0 : root_->height; }
  bool empty() const { return root_ == nullptr; }

  void Clear() {
    root_.reset();
    head_ = tail_ = nullptr;
    size_ = leaf_count_ = 0;
  }

  // For tests: the split order, AVL balance and stored heights, parent links,
  // the leaf list against the in-order leaves, and the counts.
  Status CheckInvariants() const {
    if (root_ == nullptr) return CheckEmpty();
    if (root_->parent != nullptr) return InternalError("root has a parent");
    std::vector<const Node*> leaves;
    leaves.reserve(leaf_count_);
    if (Status status = CheckSubtree(root_.get(), leaves); !status.ok()) return status;
    if (Status status = CheckLeafList(leaves); !status.ok()) return status;
    return CheckCounts(leaves);
  }

 private:
  // One type for both kinds of node: leaves are one per distinct key, so the
  // unused fields cost little, and rotations and ownership stay simple.
  struct Node {
    // A leaf's key, or an inner node's split: the largest key in its left subtree.
    int key = 0;
    int height = 1;           // nodes on the longest path down to a leaf
    Node* parent = nullptr;   // non-owning; null at the root
    std::unique_ptr<Node> left;   // inner nodes: both children set;
    std::unique_ptr<Node> right;  // leaves: both null
    std::vector<Value> values;    // leaves only, never empty in a leaf
    Node* prev = nullptr;         // leaves only, non-owning: the
    Node* next = nullptr;         // neighbours in key order

    bool is_leaf() const { return left == nullptr; }
  };

  static std::unique_ptr<Node> MakeLeaf(int key, Value value) {
    auto leaf = std::make_unique<Node>();
    leaf->key = key;
    leaf->values.push_back(std::move(value));
    return leaf;
  }

  // The leaf with the smallest key >= `key`, or the last leaf when every key
  // is smaller. Requires a non-empty tree.
  Node* FindLeaf(int key) const {
    Node* node = root_.get();
    while (!node->is_leaf()) node = key <= node->key ? node->left.get() : node->right.get();
    return node;
  }

  // The owner of `node`: root_ or one of its parent's child pointers.
  std::unique_ptr<Node>& SlotOf(Node* node) {
    if (node->parent == nullptr) return root_;
    return node->parent->left.get() == node ? node->parent->left : node->parent->right;
  }

  // Puts `leaf` and the new leaf `fresh` under a new inner node where `leaf`
  // was. FindLeaf returned `leaf`, so `fresh` is its predecessor, or its
  // successor when fresh's key is past every key; no other split changes.
  void SplitLeaf(Node* leaf, std::unique_ptr<Node> fresh) {
    auto inner = std::make_unique<Node>();  // allocate before touching the tree
    Node* added = fresh.get();
    std::unique_ptr<Node>& slot = SlotOf(leaf);
    std::unique_ptr<Node> old = std::move(slot);
    if (added->key < leaf->key) {
      inner->left = std::move(fresh);
      inner->right = std::move(old);
      LinkBefore(added, leaf);
    } else {
      inner->left = std::move(old);
      inner->right = std::move(fresh);
      LinkAfter(leaf, added);
    }
    inner->key = inner->left->key;
    inner->height = 2;
    inner->parent = leaf->parent;
    inner->left->parent = inner->right->parent = inner.get();
    Node* above = inner->parent;
    slot = std::move(inner);
    RebalanceUpFrom(above);
  }

  void LinkBefore(Node* added, Node* anchor) {
    added->prev = anchor->prev;
    added->next = anchor;
    (anchor->prev != nullptr ? anchor->prev->next : head_) = added;
    anchor->prev = added;
  }

  void LinkAfter(Node* anchor, Node* added) {
    added->prev = anchor;
    added->next = anchor->next;
    (anchor->next != nullptr ? anchor->next->prev : tail_) = added;
    anchor->next = added;
  }

  void Unlink(Node* leaf) {
    (leaf->prev != nullptr ? leaf->prev->next : head_) = leaf->next;
    (leaf->next != nullptr ? leaf->next->prev : tail_) = leaf->prev;
  }

  // Drops an emptied leaf: its sibling takes its parent's place.
  void RemoveLeaf(Node* leaf) {
    --leaf_count_;
    Unlink(leaf);
    Node* parent = leaf->parent;
    if (parent == nullptr) {
      root_.reset();
      return;
    }
    Node* above = parent->parent;
    // The parent's split vanishes with it; the one split above that named this
    // leaf's key now sits between its predecessor and successor.
    RenameSplit(above, leaf->key, leaf->prev);
    std::unique_ptr<Node> sibling =
        parent->left.get() == leaf ? std::move(parent->right) : std::move(parent->left);
    sibling->parent = above;
    SlotOf(parent) = std::move(sibling);  // frees parent and leaf
    RebalanceUpFrom(above);
  }

  // Splits are distinct keys, so at most one ancestor holds `gone`. If one
  // does, the removed leaf was the largest of a left subtree with at least two
  // leaves, so it has a predecessor.
  static void RenameSplit(Node* ancestor, int gone, const Node* predecessor) {
    for (; ancestor != nullptr; ancestor = ancestor->parent) {
      if (ancestor->key == gone) {
        assert(predecessor != nullptr);
        ancestor->key = predecessor->key;
        return;
      }
    }
  }

  // Restores heights and AVL balance on the path from `node` to the root.
  // Walking the whole path (rather than stopping once a height is unchanged)
  // costs O(log N) either way and keeps one code path for insert and remove.
  void RebalanceUpFrom(Node* node) {
    while (node != nullptr) node = Rebalance(node)->parent;
  }

  // Fixes one node whose subtrees are balanced and differ in height by at
  // most 2; returns the node now in its place.
  Node* Rebalance(Node* node) {
    UpdateHeight(node);
    const int balance = Balance(node);
    if (balance > 1) {
      if (Balance(node->left.get()) < 0) RotateLeft(node->left.get());
      return RotateRight(node);
    }
    if (balance < -1) {
      if (Balance(node->right.get()) > 0) RotateRight(node->right.get());
      return RotateLeft(node);
    }
    return node;
  }

  static int Balance(const Node* node) {
    return node->is_leaf() ? 0 : node->left->height - node->right->height;
  }

  static void UpdateHeight(Node* node) {
    if (!node->is_leaf()) node->height = 1 + std::max(node->left->height, node->right->height);
  }

  // x's left child y takes x's place; y's right subtree moves under x. The
  // leaf order is unchanged, so both splits stay right as they are.
  Node* RotateRight(Node* x) {
    std::unique_ptr<Node>& slot = SlotOf(x);
    std::unique_ptr<Node> x_owner = std::move(slot);
    std::unique_ptr<Node> y_owner = std::move(x->left);
    Node* y = y_owner.get();
    x->left = std::move(y->right);
    x->left->parent = x;
    y->parent = x->parent;
    x->parent = y;
    y->right = std::move(x_owner);
    UpdateHeight(x);
    UpdateHeight(y);
    slot = std::move(y_owner);
    return y;
  }

  // The mirror image of RotateRight.
  Node* RotateLeft(Node* x) {
    std::unique_ptr<Node>& slot = SlotOf(x);
    std::unique_ptr<Node> x_owner = std::move(slot);
    std::unique_ptr<Node> y_owner = std::move(x->right);
    Node* y = y_owner.get();
    x->right = std::move(y->left);
    x->right->parent = x;
    y->parent = x->parent;
    x->parent = y;
    y->left = std::move(x_owner);
    UpdateHeight(x);
    UpdateHeight(y);
    slot = std::move(y_owner);
    return y;
  }

  // A deep copy, rebuilt bottom-up from the other tree's leaf list.
  void CopyFrom(const RangeTree& other) {
    std::vector<std::unique_ptr<Node>> leaves;
    leaves.reserve(other.leaf_count_);
    for (const Node* leaf = other.head_; leaf != nullptr; leaf = leaf->next) {
      auto copy = std::make_unique<Node>();
      copy->key = leaf->key;
      copy->values = leaf->values;
      if (!leaves.empty()) {
        copy->prev = leaves.back().get();
        leaves.back()->next = copy.get();
      }
      leaves.push_back(std::move(copy));
    }
    if (leaves.empty()) return;
    head_ = leaves.front().get();
    tail_ = leaves.back().get();
    root_ = BuildBalanced(leaves, 0, leaves.size(), nullptr);
    size_ = other.size_;
    leaf_count_ = other.leaf_count_;
  }

  // A perfectly balanced tree over leaves[begin, end): halves differ by at most
  // one leaf, so heights differ by at most one.
  static std::unique_ptr<Node> BuildBalanced(std::vector<std::unique_ptr<Node>>& leaves,
                                             std::size_t begin, std::size_t end, Node* parent) {
    if (end - begin == 1) {
      leaves[begin]->parent = parent;
      return std::move(leaves[begin]);
    }
    const std::size_t mid = begin + (end - begin) / 2;
    auto inner = std::make_unique<Node>();
    inner->key = leaves[mid - 1]->key;  // read before the leaf is moved into the tree
    inner->parent = parent;
    inner->left = BuildBalanced(leaves, begin, mid, inner.get());
    inner->right = BuildBalanced(leaves, mid, end, inner.get());
    UpdateHeight(inner.get());
    return inner;
  }

  void StealFrom(RangeTree& other) noexcept {
    root_ = std::move(other.root_);
    head_ = std::exchange(other.head_, nullptr);
    tail_ = std::exchange(other.tail_, nullptr);
    size_ = std::exchange(other.size_, 0);
    leaf_count_ = std::exchange(other.leaf_count_, 0);
  }

  Status CheckEmpty() const {
    if (head_ != nullptr || tail_ != nullptr) return InternalError("empty tree has a leaf list");
    if (size_ != 0 || leaf_count_ != 0) {
      return InternalError("empty tree counts " + std::to_string(size_) + " values in " +
                           std::to_string(leaf_count_) + " leaves");
    }
    return Status::Ok();
  }

  // Appends the subtree's leaves to `leaves` in order, checking every node.
  static Status CheckSubtree(const Node* node, std::vector<const Node*>& leaves) {
    if (node->is_leaf()) return CheckLeaf(node, leaves);
    const std::string where = "inner node with split " + std::to_string(node->key);
    if (node->right == nullptr) return InternalError(where + " has no right child");
    if (node->left->parent != node || node->right->parent != node) {
      return InternalError(where + " is not its children's parent");
    }
    if (Status status = CheckSubtree(node->left.get(), leaves); !status.ok()) return status;
    const int left_max = leaves.back()->key;
    const std::size_t first_right = leaves.size();
    if (Status status = CheckSubtree(node->right.get(), leaves); !status.ok()) return status;
    const int right_min = leaves[first_right]->key;
    if (node->key != left_max) {
      return InternalError(where + " is not its left subtree's largest key " +
                           std::to_string(left_max));
    }
    if (right_min <= node->key) {
      return InternalError(where + " has key " + std::to_string(right_min) + " on its right");
    }
    if (node->height != 1 + std::max(node->left->height, node->right->height)) {
      return InternalError(where + " stores a wrong height " + std::to_string(node->height));
    }
    if (Balance(node) < -1 || Balance(node) > 1) {
      return InternalError(where + " is out of AVL balance by " + std::to_string(Balance(node)));
    }
    return Status::Ok();
  }

  static Status CheckLeaf(const Node* leaf, std::vector<const Node*>& leaves) {
    const std::string where = "leaf " + std::to_string(leaf->key);
    if (leaf->right != nullptr) return InternalError(where + " has a right child");
    if (leaf->height != 1) return InternalError(where + " has height " + std::to_string(leaf->height));
    if (leaf->values.empty()) return InternalError(where + " holds no values");
    leaves.push_back(leaf);
    return Status::Ok();
  }

  // The list from head_ must visit exactly the in-order leaves, each linked
  // back to the one before, ending at tail_, with keys strictly ascending.
  Status CheckLeafList(const std::vector<const Node*>& leaves) const {
    const Node* previous = nullptr;
    const Node* leaf = head_;
    for (std::size_t i = 0; i < leaves.size(); ++i, previous = leaf, leaf = leaf->next) {
      const std::string where = "leaf list position " + std::to_string(i);
      if (leaf != leaves[i]) return InternalError(where + " is not the in-order leaf");
      if (leaf->prev != previous) return InternalError(where + " has a wrong prev link");
      if (previous != nullptr && previous->key >= leaf->key) {
        return InternalError(where + " is out of key order");
      }
    }
    if (leaf != nullptr) return InternalError("leaf list is longer than the tree's leaves");
    if (tail_ != previous) return InternalError("tail is not the last leaf");
    return Status::Ok();
  }

  Status CheckCounts(const std::vector<const Node*>& leaves) const {
    std::size_t values = 0;
    for (const Node* leaf : leaves) values += leaf->values.size();
    if (values != size_) {
      return InternalError("size() is " + std::to_string(size_) + " but leaves hold " +
                           std::to_string(values));
    }
    if (leaves.size() != leaf_count_) {
      return InternalError("leaf_count() is " + std::to_string(leaf_count_) + " but there are " +
                           std::to_string(leaves.size()));
    }
    return Status::Ok();
  }

  std::unique_ptr<Node> root_;
  Node* head_ = nullptr;  // non-owning: smallest-key leaf
  Node* tail_ = nullptr;  // non-owning: largest-key leaf
  std::size_t size_ = 0;
  std::size_t leaf_count_ = 0;
};

}  // namespace placerec
