//! Arithmetic expressions of scenario files: parsed and compiled once, evaluated without
//! allocation.
//!
//! Grammar (usual precedence; `^` binds tighter than unary minus and is right-associative, so
//! `-x^2 = -(x^2)` and `2^3^2 = 2^9`):
//!
//! ```text
//! expr   = term   { ("+" | "-") term }
//! term   = unary  { ("*" | "/") unary }
//! unary  = "-" unary | "+" unary | power
//! power  = atom [ "^" unary ]
//! atom   = number | name | name "(" expr { "," expr } ")" | "(" expr ")"
//! ```
//!
//! Names are variables (given by the caller's [`Resolver`]: time, input, states), constants
//! (`pi` and the caller's parameters, folded into the program) and the functions of
//! [`Func`]. `step(s)` is 0 for `s < 0` and 1 for `s ≥ 0`; `square(s, p)` is +1 on the first
//! half of each period `p` from `s = 0` and −1 on the second ([`crate::signal::square_wave`]).
//!
//! The discontinuities in time that an expression declares are found when it is compiled
//! ([`Compiled::switches`]): the argument of `step`, `sign`, `floor`, `ceil` and the first
//! argument of `square` must be either independent of time (a switch driven by the states,
//! left to the integrator's error control) or affine in time with constant coefficients,
//! `a·t + b`; `square`'s period must be a positive constant. Anything else is an error.
//!
//! No published crate was used: the candidates checked (exmex 0.21, fasteval 0.2, meval 0.2,
//! mathexpr 0.1; evalexpr is AGPL) either give `-x^2` the value `x^2` (exmex), allocate while
//! evaluating beyond a size or on every call, are unmaintained, or give neither error
//! positions nor the syntax tree needed to find the switching times.

use std::fmt;

/// Largest evaluation stack an expression may need (its nesting depth).
pub const MAX_STACK: usize = 32;

/// A parse or compile error at a character column (1-based) of the expression.
#[derive(Clone, Debug, PartialEq)]
pub struct ExprError {
    /// Column (1-based, in characters) where the problem starts.
    pub column: usize,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ExprError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "column {}: {}", self.column, self.message)
    }
}

/// What a name in an expression stands for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Symbol {
    /// The variable in slot `i` of the evaluation array.
    Var(usize),
    /// A constant (a parameter), folded in when compiled.
    Const(f64),
}

/// Why a name may not be used where it is written.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum NameError {
    /// No such name here; `known` lists the names there are.
    #[error("unknown name `{name}` (the names here: {known})")]
    Unknown {
        /// The name.
        name: String,
        /// The names that may be used, comma-separated.
        known: String,
    },
    /// The name exists but may not be used here.
    #[error("{why}")]
    NotAllowed {
        /// The name.
        name: String,
        /// Why not (the rule and its source).
        why: String,
    },
}

/// Resolves a name to a symbol, or says why it may not be used here.
pub trait Resolver {
    /// The symbol of `name`.
    ///
    /// # Errors
    /// A [`NameError`], reported at the name's position.
    fn resolve(&self, name: &str) -> Result<Symbol, NameError>;
    /// The slot of time `t`, if time may be used.
    fn time_slot(&self) -> Option<usize>;
}

/// Functions of one or two arguments.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
    /// sin
    Sin,
    /// cos
    Cos,
    /// tan
    Tan,
    /// asin
    Asin,
    /// acos
    Acos,
    /// atan
    Atan,
    /// sinh
    Sinh,
    /// cosh
    Cosh,
    /// tanh
    Tanh,
    /// exp
    Exp,
    /// natural logarithm (`ln` and `log`)
    Ln,
    /// base-10 logarithm
    Log10,
    /// sqrt
    Sqrt,
    /// abs
    Abs,
    /// sign: −1, 0 or +1
    Sign,
    /// floor
    Floor,
    /// ceil
    Ceil,
    /// `step(s)`: 0 for `s < 0`, 1 for `s ≥ 0`
    Step,
    /// min(a, b)
    Min,
    /// max(a, b)
    Max,
    /// atan2(y, x)
    Atan2,
    /// `square(s, p)`: +1 on the first half of each period, −1 on the second
    Square,
}

impl Func {
    /// Every function with its name (two names for the natural logarithm).
    pub const ALL: [(&'static str, Func); 23] = [
        ("sin", Func::Sin),
        ("cos", Func::Cos),
        ("tan", Func::Tan),
        ("asin", Func::Asin),
        ("acos", Func::Acos),
        ("atan", Func::Atan),
        ("sinh", Func::Sinh),
        ("cosh", Func::Cosh),
        ("tanh", Func::Tanh),
        ("exp", Func::Exp),
        ("ln", Func::Ln),
        ("log", Func::Ln),
        ("log10", Func::Log10),
        ("sqrt", Func::Sqrt),
        ("abs", Func::Abs),
        ("sign", Func::Sign),
        ("floor", Func::Floor),
        ("ceil", Func::Ceil),
        ("step", Func::Step),
        ("min", Func::Min),
        ("max", Func::Max),
        ("atan2", Func::Atan2),
        ("square", Func::Square),
    ];

    /// The function called `name`.
    #[must_use]
    pub fn by_name(name: &str) -> Option<Func> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|&(_, f)| f)
    }

    /// Number of arguments.
    #[must_use]
    pub fn arity(self) -> usize {
        match self {
            Func::Min | Func::Max | Func::Atan2 | Func::Square => 2,
            _ => 1,
        }
    }

    fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, f)| *f == self)
            .map_or("?", |&(n, _)| n)
    }

    /// Value of a one-argument function.
    #[must_use]
    pub fn apply1(self, a: f64) -> f64 {
        match self {
            Func::Sin => a.sin(),
            Func::Cos => a.cos(),
            Func::Tan => a.tan(),
            Func::Asin => a.asin(),
            Func::Acos => a.acos(),
            Func::Atan => a.atan(),
            Func::Sinh => a.sinh(),
            Func::Cosh => a.cosh(),
            Func::Tanh => a.tanh(),
            Func::Exp => a.exp(),
            Func::Ln => a.ln(),
            Func::Log10 => a.log10(),
            Func::Sqrt => a.sqrt(),
            Func::Abs => a.abs(),
            Func::Sign => {
                if a > 0.0 {
                    1.0
                } else if a < 0.0 {
                    -1.0
                } else if a == 0.0 {
                    0.0
                } else {
                    f64::NAN
                }
            }
            Func::Floor => a.floor(),
            Func::Ceil => a.ceil(),
            Func::Step => {
                if a >= 0.0 {
                    1.0
                } else if a < 0.0 {
                    0.0
                } else {
                    f64::NAN
                }
            }
            _ => f64::NAN,
        }
    }

    /// Value of a two-argument function.
    #[must_use]
    pub fn apply2(self, a: f64, b: f64) -> f64 {
        match self {
            Func::Min => a.min(b),
            Func::Max => a.max(b),
            Func::Atan2 => a.atan2(b),
            Func::Square => crate::signal::square_wave(a, b),
            _ => f64::NAN,
        }
    }
}

/// Binary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Bin {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

impl Bin {
    #[inline]
    fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Bin::Add => a + b,
            Bin::Sub => a - b,
            Bin::Mul => a * b,
            Bin::Div => a / b,
            Bin::Pow => pow(a, b),
        }
    }
}

/// `a^b`: an integer exponent of modest size by repeated multiplication (`powi`), any other
/// by `powf`.
fn pow(a: f64, b: f64) -> f64 {
    if b == b.trunc() && b.abs() <= 64.0 {
        a.powi(b as i32)
    } else {
        a.powf(b)
    }
}

/// The syntax tree, with the column of each node for error messages.
#[derive(Clone, Debug, PartialEq)]
enum Node {
    Num(f64),
    Var(usize),
    Neg(Box<Node>),
    Bin(Bin, Box<Node>, Box<Node>),
    Call(Func, Vec<Node>, usize),
}

/// Tokens with their column.
#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Name(String),
    Op(char),
    End,
}

struct Lexer<'a> {
    chars: Vec<(usize, char)>,
    i: usize,
    text: &'a str,
}

impl<'a> Lexer<'a> {
    fn new(text: &'a str) -> Self {
        Self {
            chars: text.chars().enumerate().map(|(i, c)| (i + 1, c)).collect(),
            i: 0,
            text,
        }
    }

    fn err(column: usize, message: impl Into<String>) -> ExprError {
        ExprError {
            column,
            message: message.into(),
        }
    }

    /// The next token and its column.
    fn next(&mut self) -> Result<(Tok, usize), ExprError> {
        while self.i < self.chars.len() && self.chars[self.i].1.is_whitespace() {
            self.i += 1;
        }
        let Some(&(col, c)) = self.chars.get(self.i) else {
            return Ok((Tok::End, self.text.chars().count() + 1));
        };
        if c.is_ascii_digit() || c == '.' {
            let start = self.i;
            while self.i < self.chars.len()
                && (self.chars[self.i].1.is_ascii_digit() || self.chars[self.i].1 == '.')
            {
                self.i += 1;
            }
            if self.i < self.chars.len() && matches!(self.chars[self.i].1, 'e' | 'E') {
                let save = self.i;
                self.i += 1;
                if self.i < self.chars.len() && matches!(self.chars[self.i].1, '+' | '-') {
                    self.i += 1;
                }
                let digits = self.i;
                while self.i < self.chars.len() && self.chars[self.i].1.is_ascii_digit() {
                    self.i += 1;
                }
                if self.i == digits {
                    self.i = save;
                }
            }
            let s: String = self.chars[start..self.i].iter().map(|p| p.1).collect();
            return s
                .parse::<f64>()
                .map(|v| (Tok::Num(v), col))
                .map_err(|_| Self::err(col, format!("`{s}` is not a number")));
        }
        if c.is_ascii_alphabetic() || c == '_' {
            let start = self.i;
            while self.i < self.chars.len()
                && (self.chars[self.i].1.is_ascii_alphanumeric() || self.chars[self.i].1 == '_')
            {
                self.i += 1;
            }
            let s: String = self.chars[start..self.i].iter().map(|p| p.1).collect();
            return Ok((Tok::Name(s), col));
        }
        if "+-*/^(),".contains(c) {
            self.i += 1;
            return Ok((Tok::Op(c), col));
        }
        Err(Self::err(col, format!("unexpected character `{c}`")))
    }
}

struct Parser<'a, R: Resolver + ?Sized> {
    lex: Lexer<'a>,
    tok: Tok,
    col: usize,
    resolver: &'a R,
}

impl<'a, R: Resolver + ?Sized> Parser<'a, R> {
    fn bump(&mut self) -> Result<(), ExprError> {
        let (t, c) = self.lex.next()?;
        self.tok = t;
        self.col = c;
        Ok(())
    }

    fn describe(&self) -> String {
        match &self.tok {
            Tok::Num(v) => format!("number {v}"),
            Tok::Name(n) => format!("`{n}`"),
            Tok::Op(c) => format!("`{c}`"),
            Tok::End => "the end of the expression".to_string(),
        }
    }

    fn expect(&mut self, c: char) -> Result<(), ExprError> {
        if self.tok == Tok::Op(c) {
            self.bump()
        } else {
            Err(Lexer::err(
                self.col,
                format!("expected `{c}`, found {}", self.describe()),
            ))
        }
    }

    fn expr(&mut self) -> Result<Node, ExprError> {
        let mut lhs = self.term()?;
        loop {
            let op = match self.tok {
                Tok::Op('+') => Bin::Add,
                Tok::Op('-') => Bin::Sub,
                _ => return Ok(lhs),
            };
            self.bump()?;
            let rhs = self.term()?;
            lhs = Node::Bin(op, Box::new(lhs), Box::new(rhs));
        }
    }

    fn term(&mut self) -> Result<Node, ExprError> {
        let mut lhs = self.unary()?;
        loop {
            let op = match self.tok {
                Tok::Op('*') => Bin::Mul,
                Tok::Op('/') => Bin::Div,
                _ => return Ok(lhs),
            };
            self.bump()?;
            let rhs = self.unary()?;
            lhs = Node::Bin(op, Box::new(lhs), Box::new(rhs));
        }
    }

    fn unary(&mut self) -> Result<Node, ExprError> {
        match self.tok {
            Tok::Op('-') => {
                self.bump()?;
                Ok(Node::Neg(Box::new(self.unary()?)))
            }
            Tok::Op('+') => {
                self.bump()?;
                self.unary()
            }
            _ => self.power(),
        }
    }

    fn power(&mut self) -> Result<Node, ExprError> {
        let base = self.atom()?;
        if self.tok == Tok::Op('^') {
            self.bump()?;
            let exp = self.unary()?;
            return Ok(Node::Bin(Bin::Pow, Box::new(base), Box::new(exp)));
        }
        Ok(base)
    }

    fn atom(&mut self) -> Result<Node, ExprError> {
        let col = self.col;
        match self.tok.clone() {
            Tok::Num(v) => {
                self.bump()?;
                Ok(Node::Num(v))
            }
            Tok::Op('(') => {
                self.bump()?;
                let e = self.expr()?;
                self.expect(')')?;
                Ok(e)
            }
            Tok::Name(name) => {
                self.bump()?;
                if self.tok == Tok::Op('(') {
                    let Some(f) = Func::by_name(&name) else {
                        return Err(Lexer::err(col, format!("unknown function `{name}`")));
                    };
                    self.bump()?;
                    let mut args = vec![self.expr()?];
                    while self.tok == Tok::Op(',') {
                        self.bump()?;
                        args.push(self.expr()?);
                    }
                    self.expect(')')?;
                    if args.len() != f.arity() {
                        return Err(Lexer::err(
                            col,
                            format!(
                                "{name}() takes {} argument{}, got {}",
                                f.arity(),
                                if f.arity() == 1 { "" } else { "s" },
                                args.len()
                            ),
                        ));
                    }
                    return Ok(Node::Call(f, args, col));
                }
                if Func::by_name(&name).is_some() {
                    return Err(Lexer::err(
                        col,
                        format!("`{name}` is a function: write {name}(…)"),
                    ));
                }
                if name == "pi" {
                    return Ok(Node::Num(std::f64::consts::PI));
                }
                match self.resolver.resolve(&name) {
                    Ok(Symbol::Var(i)) => Ok(Node::Var(i)),
                    Ok(Symbol::Const(v)) => Ok(Node::Num(v)),
                    Err(e) => Err(Lexer::err(col, e.to_string())),
                }
            }
            _ => Err(Lexer::err(
                col,
                format!(
                    "expected a number, a name or `(`, found {}",
                    self.describe()
                ),
            )),
        }
    }
}

/// `a·t + b` with constant `a`, `b`; `None` when the node is not of that form.
fn affine(n: &Node, t: Option<usize>) -> Option<(f64, f64)> {
    match n {
        Node::Num(v) => Some((0.0, *v)),
        Node::Var(i) => (Some(*i) == t).then_some((1.0, 0.0)),
        Node::Neg(a) => affine(a, t).map(|(a, b)| (-a, -b)),
        Node::Bin(op, l, r) => {
            let (la, lb) = affine(l, t)?;
            let (ra, rb) = affine(r, t)?;
            match op {
                Bin::Add => Some((la + ra, lb + rb)),
                Bin::Sub => Some((la - ra, lb - rb)),
                Bin::Mul if la == 0.0 => Some((lb * ra, lb * rb)),
                Bin::Mul if ra == 0.0 => Some((la * rb, lb * rb)),
                Bin::Div if ra == 0.0 => Some((la / rb, lb / rb)),
                Bin::Pow if la == 0.0 && ra == 0.0 => Some((0.0, pow(lb, rb))),
                _ => None,
            }
        }
        Node::Call(f, args, _) => {
            // constant only if every argument is constant
            let vals: Option<Vec<f64>> = args
                .iter()
                .map(|a| affine(a, t).and_then(|(a, b)| (a == 0.0).then_some(b)))
                .collect();
            let v = vals?;
            Some((
                0.0,
                if v.len() == 1 {
                    f.apply1(v[0])
                } else {
                    f.apply2(v[0], v[1])
                },
            ))
        }
    }
}

fn uses_var(n: &Node, slot: usize) -> bool {
    match n {
        Node::Num(_) => false,
        Node::Var(i) => *i == slot,
        Node::Neg(a) => uses_var(a, slot),
        Node::Bin(_, l, r) => uses_var(l, slot) || uses_var(r, slot),
        Node::Call(_, args, _) => args.iter().any(|a| uses_var(a, slot)),
    }
}

/// A discontinuity in time declared by an expression.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Switch {
    /// One switch at this time (`step`, `sign` of `a·t + b`).
    At(f64),
    /// Switches at `(k·spacing − b)/a` for every integer `k` (`square`: spacing `period/2`;
    /// `floor`, `ceil`: spacing 1), where the argument is `a·t + b`.
    Periodic {
        /// Coefficient `a ≠ 0` of t.
        a: f64,
        /// Constant term `b`.
        b: f64,
        /// Spacing of the argument's switching values.
        spacing: f64,
    },
}

impl Switch {
    /// The switching times in `[0, horizon]`, at most [`crate::signal::MAX_SWITCHES`]` + 1`.
    #[must_use]
    pub fn times(&self, horizon: f64) -> Vec<f64> {
        match *self {
            Switch::At(t) => vec![t],
            Switch::Periodic { a, b, spacing } => {
                // argument a·t + b runs over [lo, hi] for t in [0, horizon]
                let (v0, v1) = (b, a * horizon + b);
                let (lo, hi) = if v0 <= v1 { (v0, v1) } else { (v1, v0) };
                let mut out = Vec::new();
                let mut k = (lo / spacing).ceil();
                while k * spacing <= hi {
                    let t = (k * spacing - b) / a;
                    if (0.0..=horizon).contains(&t) {
                        out.push(t);
                    }
                    if out.len() > crate::signal::MAX_SWITCHES {
                        break;
                    }
                    k += 1.0;
                }
                out.sort_by(f64::total_cmp);
                out
            }
        }
    }
}

fn find_switches(n: &Node, t: Option<usize>, out: &mut Vec<Switch>) -> Result<(), ExprError> {
    match n {
        Node::Num(_) | Node::Var(_) => Ok(()),
        Node::Neg(a) => find_switches(a, t, out),
        Node::Bin(_, l, r) => {
            find_switches(l, t, out)?;
            find_switches(r, t, out)
        }
        Node::Call(f, args, col) => {
            for a in args {
                find_switches(a, t, out)?;
            }
            let switching = matches!(
                f,
                Func::Step | Func::Sign | Func::Floor | Func::Ceil | Func::Square
            );
            if !switching {
                return Ok(());
            }
            let period = if *f == Func::Square {
                match affine(&args[1], t) {
                    Some((0.0, p)) if p > 0.0 && p.is_finite() => Some(p),
                    _ => {
                        return Err(Lexer::err(
                            *col,
                            "square() period must be a constant > 0 (numbers and parameters)",
                        ))
                    }
                }
            } else {
                None
            };
            let Some(ts) = t.filter(|&s| uses_var(&args[0], s)) else {
                // independent of time: a state-driven switch, left to the integrator
                return Ok(());
            };
            let Some((a, b)) = affine(&args[0], Some(ts)) else {
                return Err(Lexer::err(
                    *col,
                    format!(
                        "{}() argument must be affine in t (a·t + b with constant a and b) \
                         when it depends on t",
                        f.name()
                    ),
                ));
            };
            if a == 0.0 || !a.is_finite() || !b.is_finite() {
                return Ok(());
            }
            out.push(match f {
                Func::Step | Func::Sign => Switch::At(-b / a),
                Func::Square => Switch::Periodic {
                    a,
                    b,
                    spacing: 0.5 * period.unwrap_or(1.0),
                },
                _ => Switch::Periodic { a, b, spacing: 1.0 },
            });
            Ok(())
        }
    }
}

/// One instruction of the postfix program.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    Num(f64),
    Var(u32),
    Neg,
    Bin(Bin),
    /// `top op vars[i]`: a binary operation whose right operand is a variable.
    BinVar(Bin, u32),
    /// `top op v`: a binary operation whose right operand is a number.
    BinNum(Bin, f64),
    /// `x^k` with a small integer k.
    PowI(i32),
    F1(Func),
    F2(Func),
}

/// A compiled expression: a postfix program over variable slots.
#[derive(Clone, Debug, PartialEq)]
pub struct Compiled {
    /// The value of a constant expression (evaluated without running the program).
    constant: Option<f64>,
    ops: Vec<Op>,
    depth: usize,
    vars: Vec<usize>,
    switches: Vec<Switch>,
}

/// Folds constant subtrees (same operations in the same order as at run time, so the folded
/// value is the value the program would compute).
fn fold(n: Node) -> Node {
    match n {
        Node::Neg(a) => match fold(*a) {
            Node::Num(v) => Node::Num(-v),
            a => Node::Neg(Box::new(a)),
        },
        Node::Bin(op, l, r) => match (fold(*l), fold(*r)) {
            (Node::Num(a), Node::Num(b)) => Node::Num(op.apply(a, b)),
            (l, r) => Node::Bin(op, Box::new(l), Box::new(r)),
        },
        Node::Call(f, args, col) => {
            let args: Vec<Node> = args.into_iter().map(fold).collect();
            match args.as_slice() {
                [Node::Num(a)] => Node::Num(f.apply1(*a)),
                [Node::Num(a), Node::Num(b)] => Node::Num(f.apply2(*a, *b)),
                _ => Node::Call(f, args, col),
            }
        }
        n => n,
    }
}

fn emit(n: &Node, ops: &mut Vec<Op>, depth: usize, max: &mut usize) {
    *max = (*max).max(depth + 1);
    match n {
        Node::Num(v) => ops.push(Op::Num(*v)),
        Node::Var(i) => ops.push(Op::Var(*i as u32)),
        Node::Neg(a) => {
            emit(a, ops, depth, max);
            ops.push(Op::Neg);
        }
        Node::Bin(Bin::Pow, l, r) if matches!(**r, Node::Num(k) if k == k.trunc() && k.abs() <= 64.0) =>
        {
            let Node::Num(k) = **r else { unreachable!() };
            emit(l, ops, depth, max);
            ops.push(Op::PowI(k as i32));
        }
        Node::Bin(op, l, r) => {
            emit(l, ops, depth, max);
            match **r {
                Node::Var(i) => ops.push(Op::BinVar(*op, i as u32)),
                Node::Num(v) => ops.push(Op::BinNum(*op, v)),
                _ => {
                    emit(r, ops, depth + 1, max);
                    ops.push(Op::Bin(*op));
                }
            }
        }
        Node::Call(f, args, _) => {
            for (k, a) in args.iter().enumerate() {
                emit(a, ops, depth + k, max);
            }
            ops.push(if args.len() == 1 {
                Op::F1(*f)
            } else {
                Op::F2(*f)
            });
        }
    }
}

fn collect_vars(n: &Node, out: &mut Vec<usize>) {
    match n {
        Node::Num(_) => {}
        Node::Var(i) => {
            if !out.contains(i) {
                out.push(*i);
            }
        }
        Node::Neg(a) => collect_vars(a, out),
        Node::Bin(_, l, r) => {
            collect_vars(l, out);
            collect_vars(r, out);
        }
        Node::Call(_, args, _) => args.iter().for_each(|a| collect_vars(a, out)),
    }
}

impl Compiled {
    /// Parses and compiles `text`, names resolved by `resolver`.
    ///
    /// # Errors
    /// An [`ExprError`] with the column: a syntax error, an unknown or forbidden name, a wrong
    /// number of arguments, a switching function whose argument is a non-affine function of
    /// time, a non-constant `square` period, or a nesting deeper than [`MAX_STACK`].
    pub fn new<R: Resolver + ?Sized>(text: &str, resolver: &R) -> Result<Self, ExprError> {
        let mut p = Parser {
            lex: Lexer::new(text),
            tok: Tok::End,
            col: 1,
            resolver,
        };
        p.bump()?;
        if p.tok == Tok::End {
            return Err(Lexer::err(1, "empty expression"));
        }
        let tree = p.expr()?;
        if p.tok != Tok::End {
            return Err(Lexer::err(
                p.col,
                format!("unexpected {} after a complete expression", p.describe()),
            ));
        }
        let mut switches = Vec::new();
        find_switches(&tree, resolver.time_slot(), &mut switches)?;
        let tree = fold(tree);
        let mut vars = Vec::new();
        collect_vars(&tree, &mut vars);
        let mut ops = Vec::new();
        let mut depth = 0;
        emit(&tree, &mut ops, 0, &mut depth);
        if depth > MAX_STACK {
            return Err(Lexer::err(
                1,
                format!("expression nested too deeply ({depth} levels, at most {MAX_STACK})"),
            ));
        }
        let constant = match ops.as_slice() {
            [Op::Num(v)] => Some(*v),
            _ => None,
        };
        Ok(Self {
            constant,
            ops,
            depth,
            vars,
            switches,
        })
    }

    /// The value for the variables `vars` (indexed by slot). Never allocates.
    ///
    /// # Panics
    /// When `vars` is shorter than a slot the expression uses (the caller lays out the slots
    /// its resolver gave).
    #[must_use]
    #[inline]
    pub fn eval(&self, vars: &[f64]) -> f64 {
        if let Some(v) = self.constant {
            return v;
        }
        // a stack as small as the program needs (zeroing it is part of the cost)
        match self.depth {
            0..=4 => self.run::<4>(vars),
            5..=8 => self.run::<8>(vars),
            9..=16 => self.run::<16>(vars),
            _ => self.run::<MAX_STACK>(vars),
        }
    }

    /// Runs the program on a stack of `N ≥ depth` entries.
    #[inline]
    fn run<const N: usize>(&self, vars: &[f64]) -> f64 {
        let mut st = [0.0f64; N];
        let mut sp = 0usize;
        for op in &self.ops {
            match *op {
                Op::Num(v) => {
                    st[sp] = v;
                    sp += 1;
                }
                Op::Var(i) => {
                    st[sp] = vars[i as usize];
                    sp += 1;
                }
                Op::Neg => st[sp - 1] = -st[sp - 1],
                Op::PowI(k) => st[sp - 1] = st[sp - 1].powi(k),
                Op::Bin(b) => {
                    sp -= 1;
                    st[sp - 1] = b.apply(st[sp - 1], st[sp]);
                }
                Op::BinVar(b, i) => st[sp - 1] = b.apply(st[sp - 1], vars[i as usize]),
                Op::BinNum(b, v) => st[sp - 1] = b.apply(st[sp - 1], v),
                Op::F1(f) => st[sp - 1] = f.apply1(st[sp - 1]),
                Op::F2(f) => {
                    sp -= 1;
                    st[sp - 1] = f.apply2(st[sp - 1], st[sp]);
                }
            }
        }
        st[0]
    }

    /// The value when the expression is a constant (after folding parameters).
    #[must_use]
    pub fn constant(&self) -> Option<f64> {
        self.constant
    }

    /// The variable slots the expression reads (after constant folding).
    #[must_use]
    pub fn vars(&self) -> &[usize] {
        &self.vars
    }

    /// The discontinuities in time the expression declares.
    #[must_use]
    pub fn switches(&self) -> &[Switch] {
        &self.switches
    }

    /// Largest stack depth of the evaluation.
    #[must_use]
    pub fn depth(&self) -> usize {
        self.depth
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Xt;
    impl Resolver for Xt {
        fn resolve(&self, name: &str) -> Result<Symbol, NameError> {
            match name {
                "t" => Ok(Symbol::Var(0)),
                "x" => Ok(Symbol::Var(1)),
                "k" => Ok(Symbol::Const(2.0)),
                _ => Err(NameError::Unknown {
                    name: name.into(),
                    known: "t, x, k".into(),
                }),
            }
        }
        fn time_slot(&self) -> Option<usize> {
            Some(0)
        }
    }

    fn ev(s: &str, t: f64, x: f64) -> f64 {
        Compiled::new(s, &Xt).unwrap().eval(&[t, x])
    }

    #[test]
    fn precedence_and_associativity() {
        assert_eq!(ev("-x^2", 0.0, 3.0), -9.0);
        assert_eq!(ev("2^3^2", 0.0, 0.0), 512.0);
        assert_eq!(ev("2^-1", 0.0, 0.0), 0.5);
        assert_eq!(ev("1 - 2 - 3", 0.0, 0.0), -4.0);
        assert_eq!(ev("8 / 4 / 2", 0.0, 0.0), 1.0);
        assert_eq!(ev("1 + 2 * 3", 0.0, 0.0), 7.0);
        assert_eq!(ev("(1 + 2) * 3", 0.0, 0.0), 9.0);
        assert_eq!(ev("k*x", 0.0, 1.5), 3.0);
        assert_eq!(ev("1.5e-1 + .5 + 2E1", 0.0, 0.0), 20.65);
        assert_eq!(ev("x^0.5", 0.0, 4.0), 2.0);
    }

    #[test]
    fn functions() {
        assert_eq!(ev("step(t - 1)", 0.999, 0.0), 0.0);
        assert_eq!(ev("step(t - 1)", 1.0, 0.0), 1.0);
        assert_eq!(ev("square(t, 2)", 0.0, 0.0), 1.0);
        assert_eq!(ev("square(t, 2)", 0.999, 0.0), 1.0);
        assert_eq!(ev("square(t, 2)", 1.0, 0.0), -1.0);
        assert_eq!(ev("square(t, 2)", 2.0, 0.0), 1.0);
        assert_eq!(ev("min(x, 1) + max(x, 1)", 0.0, 3.0), 4.0);
        assert_eq!(ev("sign(x) + sign(-x) + sign(0)", 0.0, 3.0), 0.0);
        assert_eq!(ev("floor(x)", 0.0, -1.5), -2.0);
        assert!((ev("sin(pi/2) + ln(exp(2)) + log(1)", 0.0, 0.0) - 3.0).abs() < 1e-15);
    }

    #[test]
    fn errors_have_columns() {
        let e = Compiled::new("1 + foo*2", &Xt).unwrap_err();
        assert_eq!(e.column, 5);
        assert!(e.message.contains("foo"), "{e}");
        let e = Compiled::new("(1 + x", &Xt).unwrap_err();
        assert_eq!(e.column, 7);
        let e = Compiled::new("min(x)", &Xt).unwrap_err();
        assert_eq!(e.column, 1);
        let e = Compiled::new("1 +* 2", &Xt).unwrap_err();
        assert_eq!(e.column, 4);
        let e = Compiled::new("step(t*t)", &Xt).unwrap_err();
        assert!(e.message.contains("affine in t"), "{e}");
        let e = Compiled::new("2*square(t, x)", &Xt).unwrap_err();
        assert_eq!(e.column, 3);
        assert!(e.message.contains("period"), "{e}");
        assert!(Compiled::new("", &Xt).is_err());
        assert!(Compiled::new("1 2", &Xt).is_err());
        assert!(Compiled::new("sin", &Xt).is_err());
        assert!(Compiled::new("1 # 2", &Xt).is_err());
    }

    #[test]
    fn switches_are_solved() {
        let c = Compiled::new("step(2*t - 3) + step(x) + square(t - 1, k)", &Xt).unwrap();
        assert_eq!(c.switches()[0], Switch::At(1.5));
        assert_eq!(c.switches().len(), 2);
        assert_eq!(c.switches()[1].times(3.0), vec![0.0, 1.0, 2.0, 3.0]);
        let c = Compiled::new("floor(t/2)", &Xt).unwrap();
        assert_eq!(c.switches()[0].times(5.0), vec![0.0, 2.0, 4.0]);
    }

    #[test]
    fn deep_nesting_is_rejected() {
        let s = format!("{}x{}", "(1+".repeat(60), ")".repeat(60));
        let e = Compiled::new(&s, &Xt).unwrap_err();
        assert!(e.message.contains("nested"), "{e}");
    }
}
