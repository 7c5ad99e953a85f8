//! Expressions compiled once into a register program that runs on every [`Scalar`].
//!
//! [`Builder`] turns resolved expressions into a DAG with common subexpressions
//! shared (hash-consing), constants folded in f64, products with 1 and quotients
//! by 1 dropped (exact), integer powers as products, `sin(a − b)` and `a + c·b`
//! fused and a difference of the two ends of an edge loaded at once; [`Program`] is its
//! instruction list with registers reused once a value is dead. [`Program::run`] executes each instruction over a whole
//! block of up to [`BLOCK`] edges or nodes before the next, so the dispatch is paid
//! once per block, not per element; the registers are the caller's scratch.
//!
//! Every instruction computes exactly what the same expression written in Rust
//! over the same `Scalar` computes (same operations, same operand order; a·b + c is
//! never fused), so a model file reproduces a compiled model bit for bit.

use std::collections::HashMap;

use crate::Scalar;
use crate::expr::Span;

/// Edges or nodes one instruction sweeps before the next.
pub const BLOCK: usize = 32;

/// Which end of an edge a value is read at: the node being updated (`_i`) or
/// its neighbour (`_j`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    Own,
    Neighbour,
}

impl Side {
    /// The edge's other end.
    pub fn other(self) -> Side {
        match self {
            Side::Own => Side::Neighbour,
            Side::Neighbour => Side::Own,
        }
    }

    /// `own` or `neighbour`, whichever this end is.
    #[inline(always)]
    pub fn pick<T>(self, own: T, neighbour: T) -> T {
        match self {
            Side::Own => own,
            Side::Neighbour => neighbour,
        }
    }
}

/// Where a loaded value comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Source {
    /// State variable `v` of one end.
    Var(usize, Side),
    /// Per-node parameter `p` of one end.
    Param(usize, Side),
    /// Edge aggregate `a` of the node (node programs only).
    Aggregate(usize),
    /// Quantity `k` of the arc (edge programs only): 0 its weight, k ≥ 1 edge
    /// parameter k − 1.
    Edge(usize),
    /// Value `k` of the aggregate's node-side program at one end (edge programs
    /// split by [`Builder::split_ends`] only).
    End(usize, Side),
    /// Variable `minuend` at end `side` minus variable `subtrahend` at the other
    /// end (edge programs only): `x_j − x_i` read in one load.
    Difference {
        minuend: usize,
        subtrahend: usize,
        side: Side,
    },
}

impl Source {
    /// The value of a [`Source::Var`] or [`Source::Difference`] load at one edge
    /// whose ends' variables are `own` and `neighbour` (the scalar loaders of the
    /// load-time checks); panics for any other source.
    pub fn at_edge(self, own: &[f64], neighbour: &[f64]) -> f64 {
        let var = |v: usize, side: Side| side.pick(own, neighbour)[v];
        match self {
            Source::Var(v, side) => var(v, side),
            Source::Difference {
                minuend,
                subtrahend,
                side,
            } => var(minuend, side) - var(subtrahend, side.other()),
            _ => panic!("{self:?} is not a variable of an edge's ends"),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Unary {
    Neg,
    Sin,
    Cos,
    Tan,
    Exp,
    Ln,
    Sqrt,
    Tanh,
    Abs,
    Square,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Binary {
    Add,
    Sub,
    Mul,
    Div,
    Min,
    Max,
}

/// An operation with one constant operand `c`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum WithConst {
    /// a + c
    Add,
    /// a − c
    Sub,
    /// c − a
    SubFrom,
    /// c · a ([`Scalar::scale`])
    Scale,
    /// a / c
    Div,
    /// c / a
    DivInto,
    /// a^c, c not a small integer
    Pow,
}

impl Unary {
    #[inline(always)]
    fn apply<S: Scalar>(self, a: S) -> S {
        match self {
            Unary::Neg => -a,
            Unary::Sin => a.sin(),
            Unary::Cos => a.cos(),
            Unary::Tan => a.tan(),
            Unary::Exp => a.exp(),
            Unary::Ln => a.ln(),
            Unary::Sqrt => a.sqrt(),
            Unary::Tanh => a.tanh(),
            Unary::Abs => a.abs(),
            Unary::Square => a.square(),
        }
    }
}

impl Binary {
    #[inline(always)]
    fn apply<S: Scalar>(self, a: S, b: S) -> S {
        match self {
            Binary::Add => a + b,
            Binary::Sub => a - b,
            Binary::Mul => a * b,
            Binary::Div => a / b,
            Binary::Min => a.min(b),
            Binary::Max => a.max(b),
        }
    }
}

/// A value of the DAG under construction.
pub type Id = usize;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Node {
    Const(f64),
    Load(Source),
    Unary(Unary, Id),
    Binary(Binary, Id, Id),
    WithConst(WithConst, Id, f64),
    SinSub(Id, Id),
    /// a + c · b
    AddScaled(Id, Id, f64),
}

/// A node with its constants as bits, for hash-consing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Key {
    Const(u64),
    Load(Source),
    Unary(Unary, Id),
    Binary(Binary, Id, Id),
    WithConst(WithConst, Id, u64),
    SinSub(Id, Id),
    AddScaled(Id, Id, u64),
}

impl Node {
    /// The same operation on the operands `f` maps the children to (left first).
    fn with_children(self, mut f: impl FnMut(Id) -> Id) -> Node {
        match self {
            Node::Const(_) | Node::Load(_) => self,
            Node::Unary(op, a) => Node::Unary(op, f(a)),
            Node::WithConst(op, a, k) => Node::WithConst(op, f(a), k),
            Node::Binary(op, a, b) => {
                let a = f(a);
                Node::Binary(op, a, f(b))
            }
            Node::SinSub(a, b) => {
                let a = f(a);
                Node::SinSub(a, f(b))
            }
            Node::AddScaled(a, b, c) => {
                let a = f(a);
                Node::AddScaled(a, f(b), c)
            }
        }
    }

    fn key(self) -> Key {
        match self {
            Node::Const(c) => Key::Const(c.to_bits()),
            Node::Load(s) => Key::Load(s),
            Node::Unary(op, a) => Key::Unary(op, a),
            Node::Binary(op, a, b) => Key::Binary(op, a, b),
            Node::WithConst(op, a, c) => Key::WithConst(op, a, c.to_bits()),
            Node::SinSub(a, b) => Key::SinSub(a, b),
            Node::AddScaled(a, b, c) => Key::AddScaled(a, b, c.to_bits()),
        }
    }
}

/// Folding a constant went wrong (division by zero, a non-finite result).
#[derive(Debug, Clone, PartialEq)]
pub struct FoldError {
    pub span: Span,
    pub message: String,
}

/// Integer exponents up to this size become products; larger ones use `powf`.
const MAX_INTEGER_POWER: f64 = 64.0;

/// Builds the DAG of one program (several outputs may share it).
#[derive(Debug, Default)]
pub struct Builder {
    nodes: Vec<Node>,
    index: HashMap<Key, Id>,
}

impl Builder {
    fn push(&mut self, node: Node) -> Id {
        let key = node.key();
        if let Some(&id) = self.index.get(&key) {
            return id;
        }
        self.nodes.push(node);
        self.index.insert(key, self.nodes.len() - 1);
        self.nodes.len() - 1
    }

    /// The constant value of `id`, if it is one.
    pub fn constant_of(&self, id: Id) -> Option<f64> {
        match self.nodes[id] {
            Node::Const(c) => Some(c),
            _ => None,
        }
    }

    fn folded(&mut self, value: f64, span: &Span, what: &str) -> Result<Id, FoldError> {
        if value.is_finite() {
            Ok(self.push(Node::Const(value)))
        } else {
            Err(FoldError {
                span: span.clone(),
                message: format!("{what} of constants is {value}"),
            })
        }
    }

    pub fn constant(&mut self, c: f64) -> Id {
        self.push(Node::Const(c))
    }

    pub fn load(&mut self, source: Source) -> Id {
        self.push(Node::Load(source))
    }

    pub fn unary(&mut self, op: Unary, a: Id, span: &Span) -> Result<Id, FoldError> {
        if let Some(c) = self.constant_of(a) {
            return self.folded(op.apply(c), span, "this function");
        }
        if op == Unary::Sin
            && let Node::Binary(Binary::Sub, x, y) = self.nodes[a]
        {
            return Ok(self.push(Node::SinSub(x, y)));
        }
        Ok(self.push(Node::Unary(op, a)))
    }

    /// `a op b`, folded: constants computed, a constant operand as [`WithConst`],
    /// a product with 1 or a quotient by 1 as the other operand (exact), the
    /// difference of variables at opposite ends of an edge as one
    /// [`Source::Difference`] load, and a sum with a scaled value (`a + c·b`) as
    /// one operation (the product, then the sum: the same two roundings).
    pub fn binary(&mut self, op: Binary, a: Id, b: Id, span: &Span) -> Result<Id, FoldError> {
        let (ca, cb) = (self.constant_of(a), self.constant_of(b));
        if op == Binary::Div && cb == Some(0.0) {
            return Err(FoldError {
                span: span.clone(),
                message: "division by zero".into(),
            });
        }
        match (op, ca, cb) {
            (Binary::Mul | Binary::Div, None, Some(1.0)) => return Ok(a),
            (Binary::Mul, Some(1.0), None) => return Ok(b),
            _ => {}
        }
        if op == Binary::Sub
            && let (Node::Load(Source::Var(minuend, side)), Node::Load(Source::Var(subtrahend, other))) =
                (self.nodes[a], self.nodes[b])
            && side != other
        {
            return Ok(self.push(Node::Load(Source::Difference {
                minuend,
                subtrahend,
                side,
            })));
        }
        Ok(match (ca, cb) {
            (Some(x), Some(y)) => return self.folded(op.apply(x, y), span, "this operation"),
            (None, Some(c)) => match op {
                Binary::Add => self.push(Node::WithConst(WithConst::Add, a, c)),
                Binary::Sub => self.push(Node::WithConst(WithConst::Sub, a, c)),
                Binary::Mul => self.push(Node::WithConst(WithConst::Scale, a, c)),
                Binary::Div => self.push(Node::WithConst(WithConst::Div, a, c)),
                Binary::Min | Binary::Max => self.push(Node::Binary(op, a, b)),
            },
            (Some(c), None) => match op {
                // IEEE addition and multiplication commute bit for bit.
                Binary::Add => self.push(Node::WithConst(WithConst::Add, b, c)),
                Binary::Sub => self.push(Node::WithConst(WithConst::SubFrom, b, c)),
                Binary::Mul => self.push(Node::WithConst(WithConst::Scale, b, c)),
                Binary::Div => self.push(Node::WithConst(WithConst::DivInto, b, c)),
                Binary::Min | Binary::Max => self.push(Node::Binary(op, a, b)),
            },
            (None, None) => match (op, self.nodes[a], self.nodes[b]) {
                (Binary::Add, _, Node::WithConst(WithConst::Scale, x, c)) => self.push(Node::AddScaled(a, x, c)),
                (Binary::Add, Node::WithConst(WithConst::Scale, x, c), _) => self.push(Node::AddScaled(b, x, c)),
                _ => self.push(Node::Binary(op, a, b)),
            },
        })
    }

    /// `a^r` for a constant exponent: small integers as products (x² = x·x,
    /// x³ = x²·x, x⁻ⁿ = 1/xⁿ), anything else through `powf`.
    pub fn power(&mut self, a: Id, r: f64, span: &Span) -> Result<Id, FoldError> {
        if let Some(c) = self.constant_of(a) {
            return self.folded(c.powf(r), span, "this power");
        }
        if r.fract() != 0.0 || r.abs() > MAX_INTEGER_POWER {
            return Ok(self.push(Node::WithConst(WithConst::Pow, a, r)));
        }
        let n = r.abs() as u32;
        if n == 0 {
            return Ok(self.constant(1.0));
        }
        // Square-and-multiply from the highest bit: x^n.
        let mut result = a;
        for bit in (0..31 - n.leading_zeros()).rev() {
            result = self.push(Node::Unary(Unary::Square, result));
            if n & (1 << bit) != 0 {
                result = self.push(Node::Binary(Binary::Mul, result, a));
            }
        }
        if r < 0.0 {
            result = self.push(Node::WithConst(WithConst::DivInto, result, 1.0));
        }
        Ok(result)
    }

    /// The program computing `outputs` (in that order).
    pub fn finish(&self, outputs: &[Id]) -> Program {
        let n = self.nodes.len();
        let mut needed = vec![false; n];
        for &o in outputs {
            needed[o] = true;
        }
        for id in (0..n).rev() {
            if needed[id] {
                for c in children(self.nodes[id]) {
                    needed[c] = true;
                }
            }
        }
        // Last reader of each value; outputs live to the end.
        let mut last_use = vec![0usize; n];
        for id in 0..n {
            if needed[id] {
                for c in children(self.nodes[id]) {
                    last_use[c] = id;
                }
            }
        }
        for &o in outputs {
            last_use[o] = usize::MAX;
        }
        let mut register = vec![usize::MAX; n];
        let (mut free, mut registers) = (Vec::<usize>::new(), 0);
        let mut instructions = Vec::new();
        for id in (0..n).filter(|&id| needed[id]) {
            // Take the destination before freeing the operands, so an
            // instruction never overwrites what it reads.
            let dst = free.pop().unwrap_or_else(|| {
                registers += 1;
                registers - 1
            });
            register[id] = dst;
            let r = |c: Id| register[c];
            instructions.push(match self.nodes[id] {
                Node::Const(value) => Instr::Const { dst, value },
                Node::Load(source) => Instr::Load { dst, source },
                Node::Unary(op, a) => Instr::Unary { op, dst, a: r(a) },
                Node::Binary(op, a, b) => Instr::Binary {
                    op,
                    dst,
                    a: r(a),
                    b: r(b),
                },
                Node::WithConst(op, a, c) => Instr::WithConst { op, dst, a: r(a), c },
                Node::SinSub(a, b) => Instr::SinSub { dst, a: r(a), b: r(b) },
                Node::AddScaled(a, b, c) => Instr::AddScaled {
                    dst,
                    a: r(a),
                    b: r(b),
                    c,
                },
            });
            let mut operands = children(self.nodes[id]);
            operands.dedup();
            for c in operands {
                if last_use[c] == id {
                    free.push(register[c]);
                }
            }
        }
        Program {
            instructions,
            registers,
            outputs: outputs.iter().map(|&o| register[o]).collect(),
        }
    }
}

/// Which ends of an edge a value reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Ends {
    /// Constants only.
    Neither,
    One(Side),
    /// Both ends, or the arc's quantities.
    Both,
}

impl Ends {
    fn and(self, other: Ends) -> Ends {
        match (self, other) {
            (Ends::Neither, e) | (e, Ends::Neither) => e,
            (Ends::One(a), Ends::One(b)) if a == b => Ends::One(a),
            _ => Ends::Both,
        }
    }
}

/// An edge program split by [`Builder::split_ends`]: `ends` runs once per node
/// and its outputs are what `edge` loads as [`Source::End`].
#[derive(Debug, Clone, PartialEq)]
pub struct SplitEdge {
    pub edge: Program,
    pub ends: Program,
}

impl Builder {
    /// The edge program computing `output` with every one-ended subexpression
    /// (an operation reading the variables and parameters of one end only, as
    /// `1 / (1 + exp(−λ (v_j − Θ)))`) moved into a node program evaluated once per
    /// node, so an edge pays a load instead of the expression. The values are
    /// those of the same instructions on the same operands: the split program
    /// computes the unsplit one's bits. f(x_i) and f(x_j) share one node value.
    pub fn split_ends(&self, output: Id) -> SplitEdge {
        // Children precede their parents in `nodes`.
        let mut ends_of: Vec<Ends> = Vec::with_capacity(self.nodes.len());
        for &node in &self.nodes {
            let e = match node {
                Node::Const(_) => Ends::Neither,
                Node::Load(Source::Var(_, side) | Source::Param(_, side)) => Ends::One(side),
                Node::Load(_) => Ends::Both,
                node => children(node).into_iter().fold(Ends::Neither, |e, c| e.and(ends_of[c])),
            };
            ends_of.push(e);
        }
        let mut split = Splitter {
            source: self,
            ends_of,
            edge: Builder::default(),
            ends: Builder::default(),
            end_outputs: Vec::new(),
            edge_copies: HashMap::new(),
            end_copies: HashMap::new(),
        };
        let root = split.edge_copy(output);
        SplitEdge {
            edge: split.edge.finish(&[root]),
            ends: split.ends.finish(&split.end_outputs),
        }
    }
}

/// [`Builder::split_ends`] under way: the source DAG with which ends each node
/// reads, the two programs being built, and what has been copied into each.
struct Splitter<'a> {
    source: &'a Builder,
    ends_of: Vec<Ends>,
    edge: Builder,
    ends: Builder,
    /// The node program's outputs: the values the edge program loads.
    end_outputs: Vec<Id>,
    edge_copies: HashMap<Id, Id>,
    end_copies: HashMap<Id, Id>,
}

impl Splitter<'_> {
    /// Source node `id` in the edge program, its maximal one-ended operations
    /// loaded from the node program.
    fn edge_copy(&mut self, id: Id) -> Id {
        if let Some(&c) = self.edge_copies.get(&id) {
            return c;
        }
        let node = self.source.nodes[id];
        let c = match (self.ends_of[id], node) {
            (
                Ends::One(side),
                Node::Unary(..) | Node::Binary(..) | Node::WithConst(..) | Node::SinSub(..) | Node::AddScaled(..),
            ) => {
                let value = self.end_copy(id);
                let k = self.end_outputs.iter().position(|&o| o == value).unwrap_or_else(|| {
                    self.end_outputs.push(value);
                    self.end_outputs.len() - 1
                });
                self.edge.push(Node::Load(Source::End(k, side)))
            }
            _ => {
                let node = node.with_children(|c| self.edge_copy(c));
                self.edge.push(node)
            }
        };
        self.edge_copies.insert(id, c);
        c
    }

    /// One-ended source node `id` in the node program, read at the node itself.
    fn end_copy(&mut self, id: Id) -> Id {
        if let Some(&c) = self.end_copies.get(&id) {
            return c;
        }
        let node = match self.source.nodes[id] {
            Node::Load(Source::Var(v, _)) => Node::Load(Source::Var(v, Side::Own)),
            Node::Load(Source::Param(p, _)) => Node::Load(Source::Param(p, Side::Own)),
            node => node.with_children(|c| self.end_copy(c)),
        };
        let c = self.ends.push(node);
        self.end_copies.insert(id, c);
        c
    }
}

fn children(node: Node) -> Vec<Id> {
    match node {
        Node::Const(_) | Node::Load(_) => vec![],
        Node::Unary(_, a) | Node::WithConst(_, a, _) => vec![a],
        Node::Binary(_, a, b) | Node::SinSub(a, b) | Node::AddScaled(a, b, _) => vec![a, b],
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Instr {
    Const {
        dst: usize,
        value: f64,
    },
    Load {
        dst: usize,
        source: Source,
    },
    Unary {
        op: Unary,
        dst: usize,
        a: usize,
    },
    Binary {
        op: Binary,
        dst: usize,
        a: usize,
        b: usize,
    },
    WithConst {
        op: WithConst,
        dst: usize,
        a: usize,
        c: f64,
    },
    SinSub {
        dst: usize,
        a: usize,
        b: usize,
    },
    /// a + c · b
    AddScaled {
        dst: usize,
        a: usize,
        b: usize,
        c: f64,
    },
}

/// `d[t] = body(x[t])` for every t: the body is expanded into the loop (a
/// closure is a function of its own that LLVM may keep out of line, compiled
/// without the filter step's CPU features: an f32 `mul_add` in it becomes a libm
/// call per lane).
macro_rules! each {
    ($d:ident, $x:ident, |$v:ident| $body:expr) => {
        for (out, &$v) in $d.iter_mut().zip($x) {
            *out = $body;
        }
    };
}

/// `regs[dst][t] = body(regs[a][t], regs[b][t])` for t < n (a and b may be one register).
macro_rules! pairs {
    ($regs:ident, $dst:ident, $a:ident, $b:ident, $n:ident, |$u:ident, $v:ident| $body:expr) => {
        if $a == $b {
            let [d, x] = two($regs, $dst, $a);
            for (out, &$u) in d[..$n].iter_mut().zip(&x[..$n]) {
                let $v = $u;
                *out = $body;
            }
        } else {
            let [d, x, y] = $regs
                .get_disjoint_mut([$dst, $a, $b])
                .expect("the destination is never an operand");
            for ((out, &$u), &$v) in d[..$n].iter_mut().zip(&x[..$n]).zip(&y[..$n]) {
                *out = $body;
            }
        }
    };
}

/// Fills a block of loaded values: `out[t]` is `source` at element t of the block.
pub trait Loader<S> {
    fn load(&self, source: Source, out: &mut [S]);
}

/// A compiled program: instructions over registers of [`BLOCK`] values each.
#[derive(Debug, Clone, PartialEq)]
pub struct Program {
    instructions: Vec<Instr>,
    registers: usize,
    outputs: Vec<usize>,
}

impl Program {
    /// Whether the program reads `source`.
    pub fn loads(&self, source: Source) -> bool {
        self.instructions
            .iter()
            .any(|i| matches!(i, Instr::Load { source: s, .. } if *s == source))
    }

    /// Registers [`Program::run`] needs.
    pub fn registers(&self) -> usize {
        self.registers
    }

    /// The register holding each output after a run.
    pub fn outputs(&self) -> &[usize] {
        &self.outputs
    }

    /// Runs every instruction over elements 0..n (n ≤ [`BLOCK`]) of the block.
    /// Each operation has its own loop (the dispatch is outside it), and the
    /// whole interpreter inlines into its caller, so it is compiled for the
    /// filter step's CPU features like a compiled model's f.
    #[inline(always)]
    pub fn run<S: Scalar>(&self, regs: &mut [[S; BLOCK]], n: usize, loader: &impl Loader<S>) {
        for instr in &self.instructions {
            execute(instr, regs, n, loader);
        }
    }

    /// [`Program::run`] for a program of one output, whose last instruction
    /// hands element t's value to `sink` as it is computed instead of storing it
    /// (an aggregate's edge program adds it into the sums in the same loop).
    #[inline(always)]
    pub fn run_into<S: Scalar>(
        &self,
        regs: &mut [[S; BLOCK]],
        n: usize,
        loader: &impl Loader<S>,
        sink: &mut impl Sink<S>,
    ) {
        let (last, body) = self.instructions.split_last().expect("a program computes its output");
        for instr in body {
            execute(instr, regs, n, loader);
        }
        match *last {
            Instr::Const { dst, .. } | Instr::Load { dst, .. } => {
                execute(last, regs, n, loader);
                for (t, &value) in regs[dst][..n].iter().enumerate() {
                    sink.put(t, value);
                }
            }
            Instr::Unary { a, .. } | Instr::WithConst { a, .. } => {
                let x = &regs[a][..n];
                macro_rules! emit {
                    (|$v:ident| $body:expr) => {
                        for (t, &$v) in x.iter().enumerate() {
                            sink.put(t, $body);
                        }
                    };
                }
                one_operand_arms!(*last, emit)
            }
            Instr::Binary { a, b, .. } | Instr::SinSub { a, b, .. } | Instr::AddScaled { a, b, .. } => {
                let (x, y) = (&regs[a][..n], &regs[b][..n]);
                macro_rules! emit {
                    (|$u:ident, $v:ident| $body:expr) => {
                        for (t, (&$u, &$v)) in x.iter().zip(y).enumerate() {
                            sink.put(t, $body);
                        }
                    };
                }
                two_operand_arms!(*last, emit)
            }
        }
    }
}

/// Receives the values of a block's elements, element t's as `put(t, value)`,
/// in the order t = 0, 1, …
pub trait Sink<S> {
    fn put(&mut self, t: usize, value: S);
}

/// `$emit!(|v| f(v))` for the operation of `instr`, a [`Instr::Unary`] or
/// [`Instr::WithConst`]: the match is outside the loop `$emit` writes.
macro_rules! one_operand_arms {
    ($instr:expr, $emit:ident) => {
        match $instr {
            Instr::Unary { op, .. } => match op {
                Unary::Neg => $emit!(|v| -v),
                Unary::Sin => $emit!(|v| v.sin()),
                Unary::Cos => $emit!(|v| v.cos()),
                Unary::Tan => $emit!(|v| v.tan()),
                Unary::Exp => $emit!(|v| v.exp()),
                Unary::Ln => $emit!(|v| v.ln()),
                Unary::Sqrt => $emit!(|v| v.sqrt()),
                Unary::Tanh => $emit!(|v| v.tanh()),
                Unary::Abs => $emit!(|v| v.abs()),
                Unary::Square => $emit!(|v| v.square()),
            },
            Instr::WithConst { op, c, .. } => {
                let k = S::constant(c);
                match op {
                    WithConst::Add => $emit!(|v| v + k),
                    WithConst::Sub => $emit!(|v| v - k),
                    WithConst::SubFrom => $emit!(|v| k - v),
                    WithConst::Scale => $emit!(|v| v.scale(c)),
                    WithConst::Div => $emit!(|v| v / k),
                    WithConst::DivInto => $emit!(|v| k / v),
                    WithConst::Pow => $emit!(|v| v.powf(c)),
                }
            }
            _ => unreachable!("an operation of one register"),
        }
    };
}
use one_operand_arms;

/// `$emit!(|u, v| f(u, v))` for the operation of `instr`, a [`Instr::Binary`],
/// [`Instr::SinSub`] or [`Instr::AddScaled`].
macro_rules! two_operand_arms {
    ($instr:expr, $emit:ident) => {
        match $instr {
            Instr::Binary { op, .. } => match op {
                Binary::Add => $emit!(|u, v| u + v),
                Binary::Sub => $emit!(|u, v| u - v),
                Binary::Mul => $emit!(|u, v| u * v),
                Binary::Div => $emit!(|u, v| u / v),
                Binary::Min => $emit!(|u, v| u.min(v)),
                Binary::Max => $emit!(|u, v| u.max(v)),
            },
            Instr::SinSub { .. } => $emit!(|u, v| (u - v).sin()),
            Instr::AddScaled { c, .. } => $emit!(|u, v| u + v.scale(c)),
            _ => unreachable!("an operation of two registers"),
        }
    };
}
use two_operand_arms;

/// One instruction over elements 0..n of the block, into its register.
#[inline(always)]
fn execute<S: Scalar>(instr: &Instr, regs: &mut [[S; BLOCK]], n: usize, loader: &impl Loader<S>) {
    match *instr {
        Instr::Const { dst, value } => regs[dst][..n].fill(S::constant(value)),
        Instr::Load { dst, source } => loader.load(source, &mut regs[dst][..n]),
        Instr::Unary { dst, a, .. } | Instr::WithConst { dst, a, .. } => {
            let [d, x] = two(regs, dst, a);
            let (d, x) = (&mut d[..n], &x[..n]);
            macro_rules! emit {
                (|$v:ident| $body:expr) => {
                    each!(d, x, |$v| $body)
                };
            }
            one_operand_arms!(*instr, emit)
        }
        Instr::Binary { dst, a, b, .. } | Instr::SinSub { dst, a, b } | Instr::AddScaled { dst, a, b, .. } => {
            macro_rules! emit {
                (|$u:ident, $v:ident| $body:expr) => {
                    pairs!(regs, dst, a, b, n, |$u, $v| $body)
                };
            }
            two_operand_arms!(*instr, emit)
        }
    }
}

/// The destination and one operand register (distinct by construction).
#[inline(always)]
fn two<S>(regs: &mut [[S; BLOCK]], dst: usize, a: usize) -> [&mut [S; BLOCK]; 2] {
    regs.get_disjoint_mut([dst, a])
        .expect("the destination is never an operand")
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Values<'a>(&'a [f64]);

    impl Loader<f64> for Values<'_> {
        fn load(&self, source: Source, out: &mut [f64]) {
            let Source::Var(v, _) = source else { panic!("vars only") };
            out.fill(self.0[v]);
        }
    }

    fn run(b: &Builder, outputs: &[Id], x: &[f64]) -> Vec<f64> {
        let p = b.finish(outputs);
        let mut regs = vec![[0.0; BLOCK]; p.registers()];
        p.run(&mut regs, 3, &Values(x));
        p.outputs().iter().map(|&r| regs[r][2]).collect()
    }

    const S: Span = 0..0;

    #[test]
    fn integer_powers_are_products_and_shared() {
        let mut b = Builder::default();
        let x = b.load(Source::Var(0, Side::Own));
        let cube = b.power(x, 3.0, &S).unwrap();
        let square = b.power(x, 2.0, &S).unwrap();
        let inv = b.power(x, -2.0, &S).unwrap();
        let seventh = b.power(x, 7.0, &S).unwrap();
        let half = b.power(x, 0.5, &S).unwrap();
        let got = run(&b, &[cube, square, inv, seventh, half], &[1.7]);
        let x = 1.7f64;
        assert_eq!(
            got,
            vec![
                x * x * x,
                x * x,
                1.0 / (x * x),
                ((x * x * x) * (x * x * x)) * x,
                x.powf(0.5)
            ]
        );
        // x² is one node whichever power asked for it; x⁷ adds (x³)².
        let squares = b.nodes.iter().filter(|n| matches!(n, Node::Unary(Unary::Square, _)));
        assert_eq!(squares.count(), 2);
    }

    #[test]
    fn constants_fold_and_bad_constants_are_errors() {
        let mut b = Builder::default();
        let two = b.constant(2.0);
        let three = b.constant(3.0);
        let six = b.binary(Binary::Mul, two, three, &S).unwrap();
        assert_eq!(b.constant_of(six), Some(6.0));
        let zero = b.constant(0.0);
        let x = b.load(Source::Var(0, Side::Own));
        assert!(
            b.binary(Binary::Div, x, zero, &S)
                .unwrap_err()
                .message
                .contains("division by zero")
        );
        let minus = b.constant(-1.0);
        assert!(b.unary(Unary::Ln, minus, &S).unwrap_err().message.contains("NaN"));
    }

    /// Loads for one edge: each end's two variables and the arc's weight; the
    /// node-side values of both ends when the program is split.
    struct EdgeValues {
        own: [f64; 2],
        neighbour: [f64; 2],
        weight: f64,
        ends: [Vec<f64>; 2],
    }

    impl Loader<f64> for EdgeValues {
        fn load(&self, source: Source, out: &mut [f64]) {
            out.fill(match source {
                Source::Var(..) | Source::Difference { .. } => source.at_edge(&self.own, &self.neighbour),
                Source::Edge(0) => self.weight,
                Source::End(k, Side::Own) => self.ends[0][k],
                Source::End(k, Side::Neighbour) => self.ends[1][k],
                _ => panic!("not in this test"),
            });
        }
    }

    /// A split edge program computes the unsplit one's bits, pays one node value
    /// for f(x_i) and f(x_j), and keeps bare loads and two-ended terms per edge.
    #[test]
    fn one_ended_subexpressions_move_to_the_nodes_with_the_same_bits() {
        let mut b = Builder::default();
        let (vi, wi) = (b.load(Source::Var(0, Side::Own)), b.load(Source::Var(1, Side::Own)));
        let (vj, wj) = (
            b.load(Source::Var(0, Side::Neighbour)),
            b.load(Source::Var(1, Side::Neighbour)),
        );
        let weight = b.load(Source::Edge(0));
        // weight / (1 + exp(−10 v_j)) + tanh(v_i · w_i) − tanh(v_j · w_j) + sin(v_j − v_i) · w_j
        let minus_ten = b.constant(-10.0);
        let scaled = b.binary(Binary::Mul, vj, minus_ten, &S).unwrap();
        let e = b.unary(Unary::Exp, scaled, &S).unwrap();
        let one = b.constant(1.0);
        let denominator = b.binary(Binary::Add, one, e, &S).unwrap();
        let sigmoid = b.binary(Binary::Div, weight, denominator, &S).unwrap();
        let pi = b.binary(Binary::Mul, vi, wi, &S).unwrap();
        let pj = b.binary(Binary::Mul, vj, wj, &S).unwrap();
        let (ti, tj) = (
            b.unary(Unary::Tanh, pi, &S).unwrap(),
            b.unary(Unary::Tanh, pj, &S).unwrap(),
        );
        let difference = b.binary(Binary::Sub, ti, tj, &S).unwrap();
        let d = b.binary(Binary::Sub, vj, vi, &S).unwrap();
        let sine = b.unary(Unary::Sin, d, &S).unwrap();
        let coupled = b.binary(Binary::Mul, sine, wj, &S).unwrap();
        let partial = b.binary(Binary::Add, sigmoid, difference, &S).unwrap();
        let g = b.binary(Binary::Add, partial, coupled, &S).unwrap();

        let whole = b.finish(&[g]);
        let split = b.split_ends(g);
        // 1 + exp(−10 v) and tanh(v · w), once per node each.
        assert_eq!(split.ends.outputs().len(), 2);
        assert!(!split.edge.instructions.iter().any(|i| matches!(
            i,
            Instr::Unary {
                op: Unary::Exp | Unary::Tanh,
                ..
            }
        )));
        let mut rng = crate::stream::seeded(7);
        for _ in 0..100 {
            let mut draw = || rand::RngExt::random_range(&mut rng, -3.0..3.0);
            let (own, neighbour, weight) = ([draw(), draw()], [draw(), draw()], draw());
            let node = |x: [f64; 2]| {
                let p = &split.ends;
                let mut regs = vec![[0.0; BLOCK]; p.registers()];
                p.run(&mut regs, 1, &Values(&x));
                p.outputs().iter().map(|&r| regs[r][0]).collect::<Vec<f64>>()
            };
            let values = EdgeValues {
                own,
                neighbour,
                weight,
                ends: [node(own), node(neighbour)],
            };
            let value = |p: &Program| {
                let mut regs = vec![[0.0; BLOCK]; p.registers()];
                p.run(&mut regs, 1, &values);
                regs[p.outputs()[0]][0]
            };
            assert_eq!(value(&whole).to_bits(), value(&split.edge).to_bits());
        }
    }

    /// x · 1, 1 · x and x / 1 are x itself; x_j − x_i (any variables at
    /// opposite ends) is one difference load with the bits of the subtraction,
    /// and its sine the bits of sin(x_j − x_i); a difference at one end stays a
    /// subtraction.
    #[test]
    fn unit_factors_fold_and_end_differences_are_one_load() {
        let mut b = Builder::default();
        let one = b.constant(1.0);
        let x = b.load(Source::Var(0, Side::Own));
        assert_eq!(b.binary(Binary::Mul, x, one, &S).unwrap(), x);
        assert_eq!(b.binary(Binary::Mul, one, x, &S).unwrap(), x);
        assert_eq!(b.binary(Binary::Div, x, one, &S).unwrap(), x);
        assert_ne!(b.binary(Binary::Div, one, x, &S).unwrap(), x);

        let (vi, wi) = (b.load(Source::Var(0, Side::Own)), b.load(Source::Var(1, Side::Own)));
        let (vj, wj) = (
            b.load(Source::Var(0, Side::Neighbour)),
            b.load(Source::Var(1, Side::Neighbour)),
        );
        let d = b.binary(Binary::Sub, vj, vi, &S).unwrap();
        let cross = b.binary(Binary::Sub, wi, vj, &S).unwrap();
        let one_end = b.binary(Binary::Sub, wj, vj, &S).unwrap();
        let sine = b.unary(Unary::Sin, d, &S).unwrap();
        assert_eq!(
            b.nodes[d],
            Node::Load(Source::Difference {
                minuend: 0,
                subtrahend: 0,
                side: Side::Neighbour
            })
        );
        assert_eq!(
            b.nodes[cross],
            Node::Load(Source::Difference {
                minuend: 1,
                subtrahend: 0,
                side: Side::Own
            })
        );
        assert_eq!(b.nodes[one_end], Node::Binary(Binary::Sub, wj, vj));

        let program = b.finish(&[d, cross, sine]);
        let mut rng = crate::stream::seeded(11);
        for _ in 0..100 {
            let mut draw = || rand::RngExt::random_range(&mut rng, -4.0..4.0);
            let values = EdgeValues {
                own: [draw(), draw()],
                neighbour: [draw(), draw()],
                weight: 1.0,
                ends: [vec![], vec![]],
            };
            let mut regs = vec![[0.0; BLOCK]; program.registers()];
            program.run(&mut regs, 1, &values);
            let got: Vec<u64> = program.outputs().iter().map(|&r| regs[r][0].to_bits()).collect();
            let (own, neighbour) = (values.own, values.neighbour);
            let want = [
                neighbour[0] - own[0],
                own[1] - neighbour[0],
                (neighbour[0] - own[0]).sin(),
            ];
            assert_eq!(got, want.map(f64::to_bits));
        }
    }

    /// `run_into` hands the sink, element by element and in order, the bits
    /// `run` leaves in the output register, whatever the last instruction is.
    #[test]
    fn run_into_hands_the_sink_what_run_stores() {
        struct Record(Vec<(usize, u64)>);
        impl Sink<f64> for Record {
            fn put(&mut self, t: usize, value: f64) {
                self.0.push((t, value.to_bits()));
            }
        }
        struct Ramp;
        impl Loader<f64> for Ramp {
            fn load(&self, source: Source, out: &mut [f64]) {
                let Source::Var(v, _) = source else { panic!("vars only") };
                for (t, o) in out.iter_mut().enumerate() {
                    *o = 0.37 * t as f64 - 1.1 + v as f64;
                }
            }
        }
        let mut b = Builder::default();
        let x = b.load(Source::Var(0, Side::Own));
        let y = b.load(Source::Var(1, Side::Own));
        let three = b.constant(3.0);
        let tanh = b.unary(Unary::Tanh, x, &S).unwrap();
        let d = b.binary(Binary::Sub, x, y, &S).unwrap();
        let lasts = [
            b.constant(2.5),
            x,
            tanh,
            b.binary(Binary::Sub, x, three, &S).unwrap(),
            b.binary(Binary::Div, x, y, &S).unwrap(),
            b.binary(Binary::Mul, tanh, y, &S).unwrap(),
            b.unary(Unary::Sin, d, &S).unwrap(),
        ];
        for output in lasts {
            let program = b.finish(&[output]);
            let mut regs = vec![[0.0; BLOCK]; program.registers()];
            program.run(&mut regs, 7, &Ramp);
            let want: Vec<(usize, u64)> = regs[program.outputs()[0]][..7]
                .iter()
                .enumerate()
                .map(|(t, v)| (t, v.to_bits()))
                .collect();
            let mut got = Record(Vec::new());
            let mut regs = vec![[0.0; BLOCK]; program.registers()];
            program.run_into(&mut regs, 7, &Ramp, &mut got);
            assert_eq!(got.0, want, "{:?}", program.instructions.last());
        }
    }

    /// `a + c·b` and `c·b + a` are one operation with the bits of the product
    /// and the sum computed apart; a scaled value read elsewhere too keeps its
    /// own instruction.
    #[test]
    fn sums_with_a_scaled_value_are_one_operation() {
        let mut b = Builder::default();
        let x = b.load(Source::Var(0, Side::Own));
        let y = b.load(Source::Var(1, Side::Own));
        let c = b.constant(0.1);
        let cy = b.binary(Binary::Mul, c, y, &S).unwrap();
        let right = b.binary(Binary::Add, x, cy, &S).unwrap();
        let left = b.binary(Binary::Add, cy, x, &S).unwrap();
        assert_eq!(b.nodes[right], Node::AddScaled(x, y, 0.1));
        assert_eq!(right, left, "one node either way round");
        let program = b.finish(&[right]);
        assert_eq!(program.instructions.len(), 3, "two loads and the fused sum");
        let shared = b.binary(Binary::Mul, cy, x, &S).unwrap();
        let mut rng = crate::stream::seeded(5);
        for _ in 0..100 {
            let (xv, yv): (f64, f64) = (
                rand::RngExt::random_range(&mut rng, -4.0..4.0),
                rand::RngExt::random_range(&mut rng, -4.0..4.0),
            );
            let got = run(&b, &[right, shared], &[xv, yv]);
            let want = [xv + 0.1 * yv, (0.1 * yv) * xv];
            let bits = |v: &[f64]| v.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(&want));
        }
    }

    /// Registers are reused once dead, never as the destination of an
    /// instruction that reads them, and results match direct evaluation.
    #[test]
    fn register_reuse_keeps_results() {
        let mut b = Builder::default();
        let x = b.load(Source::Var(0, Side::Own));
        let y = b.load(Source::Var(1, Side::Own));
        // ((x + y) * (x − y)) / (x · y) + sin(x − y), then min with y.
        let s = b.binary(Binary::Add, x, y, &S).unwrap();
        let d = b.binary(Binary::Sub, x, y, &S).unwrap();
        let p = b.binary(Binary::Mul, s, d, &S).unwrap();
        let q = b.binary(Binary::Mul, x, y, &S).unwrap();
        let r = b.binary(Binary::Div, p, q, &S).unwrap();
        let sn = b.unary(Unary::Sin, d, &S).unwrap();
        let t = b.binary(Binary::Add, r, sn, &S).unwrap();
        let m = b.binary(Binary::Min, t, y, &S).unwrap();
        let (xv, yv) = (0.3f64, -1.1f64);
        let want_t = ((xv + yv) * (xv - yv)) / (xv * yv) + (xv - yv).sin();
        assert_eq!(run(&b, &[t, m], &[xv, yv]), vec![want_t, want_t.min(yv)]);
        assert!(b.finish(&[t]).registers() < 8);
        assert!(b.nodes.contains(&Node::SinSub(x, y)));
    }
}
