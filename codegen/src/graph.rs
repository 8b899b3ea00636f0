//! The expression graph behind [`crate::Sym`]: hash-consed nodes with constant folding as
//! they are built, dead-code elimination and operation counts.

// Float guards (`if x == 0.0`) read better than float literal patterns here.
#![allow(clippy::redundant_guards)]

use std::collections::HashMap;

/// The kind of an input array (`q`, `qd`, `qdd`, `tau`): the runtime's function-table input.
pub use udq_runtime::functions::Input as InputKind;

/// One node. Operands are indices of earlier nodes, so the node order is a topological
/// order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A constant, by its bits (so that equal constants hash-cons).
    Const(u64),
    Input(InputKind, u16),
    Add(u32, u32),
    Sub(u32, u32),
    Mul(u32, u32),
    Div(u32, u32),
    Neg(u32),
    Sin(u32),
    Cos(u32),
    Sqrt(u32),
}

impl Node {
    pub fn operands(&self) -> ([u32; 2], usize) {
        match *self {
            Node::Const(_) | Node::Input(..) => ([0, 0], 0),
            Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) | Node::Div(a, b) => ([a, b], 2),
            Node::Neg(a) | Node::Sin(a) | Node::Cos(a) | Node::Sqrt(a) => ([a, 0], 1),
        }
    }
}

pub use udq_runtime::OpCount;

/// A hash-consed expression graph.
#[derive(Default, Debug)]
pub struct Graph {
    pub nodes: Vec<Node>,
    index: HashMap<Node, u32>,
}

impl Graph {
    pub fn new() -> Self {
        Self::default()
    }

    fn intern(&mut self, n: Node) -> u32 {
        if let Some(&i) = self.index.get(&n) {
            return i;
        }
        let i = u32::try_from(self.nodes.len()).expect("fewer than 2^32 nodes");
        self.nodes.push(n);
        self.index.insert(n, i);
        i
    }

    pub fn constant(&mut self, c: f64) -> u32 {
        // -0.0 and 0.0 are the same number for every use the algorithms make of them.
        let c = if c == 0.0 { 0.0 } else { c };
        self.intern(Node::Const(c.to_bits()))
    }

    pub fn input(&mut self, kind: InputKind, i: u16) -> u32 {
        self.intern(Node::Input(kind, i))
    }

    pub fn value(&self, i: u32) -> Option<f64> {
        match self.nodes[i as usize] {
            Node::Const(b) => Some(f64::from_bits(b)),
            _ => None,
        }
    }

    fn neg_of(&self, i: u32) -> Option<u32> {
        match self.nodes[i as usize] {
            Node::Neg(a) => Some(a),
            _ => None,
        }
    }

    pub fn add(&mut self, a: u32, b: u32) -> u32 {
        match (self.value(a), self.value(b)) {
            (Some(x), Some(y)) => return self.constant(x + y),
            (Some(x), _) if x == 0.0 => return b,
            (_, Some(y)) if y == 0.0 => return a,
            _ => {}
        }
        // a + (-b) = a - b; (-a) + b = b - a
        if let Some(nb) = self.neg_of(b) {
            return self.sub(a, nb);
        }
        if let Some(na) = self.neg_of(a) {
            return self.sub(b, na);
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Add(a, b))
    }

    pub fn sub(&mut self, a: u32, b: u32) -> u32 {
        match (self.value(a), self.value(b)) {
            (Some(x), Some(y)) => return self.constant(x - y),
            (Some(x), _) if x == 0.0 => return self.neg(b),
            (_, Some(y)) if y == 0.0 => return a,
            _ => {}
        }
        if a == b {
            return self.constant(0.0);
        }
        // a - (-b) = a + b; (-a) - b = -(a + b)
        if let Some(nb) = self.neg_of(b) {
            return self.add(a, nb);
        }
        if let Some(na) = self.neg_of(a) {
            let s = self.add(na, b);
            return self.neg(s);
        }
        self.intern(Node::Sub(a, b))
    }

    pub fn mul(&mut self, a: u32, b: u32) -> u32 {
        match (self.value(a), self.value(b)) {
            (Some(x), Some(y)) => return self.constant(x * y),
            (Some(x), _) if x == 0.0 => return self.constant(0.0),
            (_, Some(y)) if y == 0.0 => return self.constant(0.0),
            (Some(x), _) if x == 1.0 => return b,
            (_, Some(y)) if y == 1.0 => return a,
            (Some(x), _) if x == -1.0 => return self.neg(b),
            (_, Some(y)) if y == -1.0 => return self.neg(a),
            _ => {}
        }
        // Pull signs out: (-a) b = -(a b), (-a)(-b) = a b; a negative constant becomes a
        // negation of its magnitude (so c x and -c x share their product).
        let (a, sa) = self.split_sign(a);
        let (b, sb) = self.split_sign(b);
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        let p = match (self.value(a), self.value(b)) {
            (Some(x), Some(y)) => self.constant(x * y),
            _ => self.intern(Node::Mul(a, b)),
        };
        if sa != sb {
            self.neg(p)
        } else {
            p
        }
    }

    /// `(|a|, a was negative)`, looking through one negation or a negative constant.
    fn split_sign(&mut self, a: u32) -> (u32, bool) {
        if let Some(na) = self.neg_of(a) {
            return (na, true);
        }
        match self.value(a) {
            Some(x) if x < 0.0 => (self.constant(-x), true),
            _ => (a, false),
        }
    }

    pub fn div(&mut self, a: u32, b: u32) -> u32 {
        match (self.value(a), self.value(b)) {
            (Some(x), Some(y)) => return self.constant(x / y),
            (_, Some(y)) if y == 1.0 => return a,
            (_, Some(y)) if y == -1.0 => return self.neg(a),
            _ => {}
        }
        let (a, sa) = self.split_sign(a);
        let (b, sb) = self.split_sign(b);
        let q = match self.value(a) {
            Some(x) if x == 0.0 => self.constant(0.0),
            _ => self.intern(Node::Div(a, b)),
        };
        if sa != sb {
            self.neg(q)
        } else {
            q
        }
    }

    pub fn neg(&mut self, a: u32) -> u32 {
        if let Some(x) = self.value(a) {
            return self.constant(-x);
        }
        if let Some(na) = self.neg_of(a) {
            return na;
        }
        // -(x - y) = y - x
        if let Node::Sub(x, y) = self.nodes[a as usize] {
            return self.sub(y, x);
        }
        self.intern(Node::Neg(a))
    }

    pub fn sin(&mut self, a: u32) -> u32 {
        match self.value(a) {
            Some(x) => self.constant(x.sin()),
            None => self.intern(Node::Sin(a)),
        }
    }

    pub fn cos(&mut self, a: u32) -> u32 {
        match self.value(a) {
            Some(x) => self.constant(x.cos()),
            None => self.intern(Node::Cos(a)),
        }
    }

    pub fn sqrt(&mut self, a: u32) -> u32 {
        match self.value(a) {
            Some(x) => self.constant(x.sqrt()),
            None => self.intern(Node::Sqrt(a)),
        }
    }

    /// Which nodes the outputs depend on (dead-code elimination).
    pub fn live(&self, outputs: &[u32]) -> Vec<bool> {
        self.live_by(outputs, |i| {
            let (ops, k) = self.nodes[i as usize].operands();
            ([ops[0], ops[1], 0], k)
        })
    }

    /// [`live`](Self::live) with each node's operands given by `operands` (up to three,
    /// and how many), for a rewritten graph such as the emitter's fused multiply-adds.
    /// Operands must be earlier nodes.
    pub fn live_by(
        &self,
        outputs: &[u32],
        operands: impl Fn(u32) -> ([u32; 3], usize),
    ) -> Vec<bool> {
        let mut live = vec![false; self.nodes.len()];
        for &o in outputs {
            live[o as usize] = true;
        }
        for i in (0..self.nodes.len()).rev() {
            if live[i] {
                let (ops, k) = operands(i as u32);
                for &o in &ops[..k] {
                    live[o as usize] = true;
                }
            }
        }
        live
    }

    /// The operations the live part of the graph executes.
    pub fn count(&self, live: &[bool]) -> OpCount {
        let mut c = OpCount::default();
        let mut trig_args: HashMap<u32, ()> = HashMap::new();
        for (i, n) in self.nodes.iter().enumerate() {
            if !live[i] {
                continue;
            }
            match *n {
                Node::Add(..) | Node::Sub(..) => c.adds += 1,
                Node::Mul(..) => c.muls += 1,
                Node::Div(..) => c.divs += 1,
                Node::Neg(..) => c.negs += 1,
                Node::Sqrt(..) => c.sqrts += 1,
                Node::Sin(a) | Node::Cos(a) => {
                    if trig_args.insert(a, ()).is_none() {
                        c.sincos += 1;
                    }
                }
                Node::Const(_) | Node::Input(..) => {}
            }
        }
        c
    }
}
