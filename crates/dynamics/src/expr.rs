//! The expression language of model files: a Pratt parser from text to [`Expr`].
//!
//! Grammar (precedence low to high; `^` and `**` are right-associative and bind
//! tighter than unary minus, so `-x^2` is `-(x^2)`):
//! ```text
//! expr  := sum
//! sum   := product (("+" | "-") product)*
//! product := unary (("*" | "/") unary)*
//! unary := "-" unary | "+" unary | power
//! power := atom (("^" | "**") unary)?
//! atom  := number | name | name "(" expr ("," expr)* ")" | "(" expr ")"
//! ```
//! Numbers are decimal with an optional fraction and exponent (`1`, `0.5`, `2e-3`).

/// A byte range within the expression text.
pub type Span = std::ops::Range<usize>;

/// A parsed expression; every node keeps the span of its text for errors.
#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum ExprKind {
    Number(f64),
    Name(String),
    Neg(Box<Expr>),
    Binary(BinaryOp, Box<Expr>, Box<Expr>),
    Call(String, Vec<Expr>),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BinaryOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

/// A syntax error at a byte range of the expression text.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntaxError {
    pub span: Span,
    pub message: String,
}

#[derive(Debug, Clone, PartialEq)]
enum Token {
    Number(f64),
    Name(String),
    Op(char),
    Pow,
    Open,
    Close,
    Comma,
    End,
}

fn describe(token: &Token) -> String {
    match token {
        Token::Number(v) => format!("number {v}"),
        Token::Name(n) => format!("`{n}`"),
        Token::Op(c) => format!("`{c}`"),
        Token::Pow => "the power operator (`^` or `**`)".into(),
        Token::Open => "`(`".into(),
        Token::Close => "`)`".into(),
        Token::Comma => "`,`".into(),
        Token::End => "the end of the expression".into(),
    }
}

fn tokenize(text: &str) -> Result<Vec<(Token, Span)>, SyntaxError> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        let start = i;
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let token = if c.is_ascii_digit() || (c == b'.' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit)) {
            while i < bytes.len() && (bytes[i].is_ascii_digit() || bytes[i] == b'.') {
                i += 1;
            }
            if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
                let mut j = i + 1;
                if j < bytes.len() && (bytes[j] == b'+' || bytes[j] == b'-') {
                    j += 1;
                }
                if j < bytes.len() && bytes[j].is_ascii_digit() {
                    i = j;
                    while i < bytes.len() && bytes[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            let literal = &text[start..i];
            match literal.parse::<f64>() {
                Ok(v) if v.is_finite() => Token::Number(v),
                Ok(_) => {
                    return Err(SyntaxError {
                        span: start..i,
                        message: format!("`{literal}` is too large for a number (not finite)"),
                    });
                }
                Err(_) => {
                    return Err(SyntaxError {
                        span: start..i,
                        message: format!("`{literal}` is not a number"),
                    });
                }
            }
        } else if c.is_ascii_alphabetic() || c == b'_' {
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            Token::Name(text[start..i].to_string())
        } else {
            i += 1;
            match c {
                b'*' if bytes.get(i) == Some(&b'*') => {
                    i += 1;
                    Token::Pow
                }
                b'^' => Token::Pow,
                b'+' | b'-' | b'*' | b'/' => Token::Op(c as char),
                b'(' => Token::Open,
                b')' => Token::Close,
                b',' => Token::Comma,
                _ => {
                    let ch = text[start..].chars().next().unwrap_or('?');
                    return Err(SyntaxError {
                        span: start..start + ch.len_utf8(),
                        message: format!("unexpected character `{}`", ch.escape_default()),
                    });
                }
            }
        };
        out.push((token, start..i));
        if out.len() > MAX_TOKENS {
            return Err(SyntaxError {
                span: start..i,
                message: format!("the expression is longer than {MAX_TOKENS} tokens"),
            });
        }
    }
    out.push((Token::End, text.len()..text.len()));
    Ok(out)
}

struct Parser {
    tokens: Vec<(Token, Span)>,
    at: usize,
    depth: usize,
}

/// Longest expression accepted, in tokens (which bounds the depth of a chain of
/// sums or products, so walking the tree never exhausts the stack either).
const MAX_TOKENS: usize = 4096;

/// Deepest nesting accepted (parentheses, unary minus, powers), so no input can
/// exhaust the stack.
const MAX_DEPTH: usize = 200;

impl Parser {
    fn peek(&self) -> &Token {
        &self.tokens[self.at].0
    }

    fn span(&self) -> Span {
        self.tokens[self.at].1.clone()
    }

    fn next(&mut self) -> (Token, Span) {
        let t = self.tokens[self.at].clone();
        if self.at + 1 < self.tokens.len() {
            self.at += 1;
        }
        t
    }

    fn unexpected(&self, wanted: &str) -> SyntaxError {
        SyntaxError {
            span: self.span(),
            message: format!("expected {wanted}, found {}", describe(self.peek())),
        }
    }

    fn enter(&mut self) -> Result<(), SyntaxError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(SyntaxError {
                span: self.span(),
                message: format!("the expression nests deeper than {MAX_DEPTH} levels"),
            });
        }
        Ok(())
    }

    fn sum(&mut self) -> Result<Expr, SyntaxError> {
        let mut left = self.product()?;
        while let Token::Op(c @ ('+' | '-')) = *self.peek() {
            self.next();
            let right = self.product()?;
            let op = if c == '+' { BinaryOp::Add } else { BinaryOp::Sub };
            left = binary(op, left, right);
        }
        Ok(left)
    }

    fn product(&mut self) -> Result<Expr, SyntaxError> {
        let mut left = self.unary()?;
        while let Token::Op(c @ ('*' | '/')) = *self.peek() {
            self.next();
            let right = self.unary()?;
            let op = if c == '*' { BinaryOp::Mul } else { BinaryOp::Div };
            left = binary(op, left, right);
        }
        Ok(left)
    }

    fn unary(&mut self) -> Result<Expr, SyntaxError> {
        self.enter()?;
        let result = match self.peek() {
            Token::Op('-') => {
                let start = self.next().1.start;
                let inner = self.unary()?;
                let span = start..inner.span.end;
                Ok(Expr {
                    kind: ExprKind::Neg(Box::new(inner)),
                    span,
                })
            }
            Token::Op('+') => {
                self.next();
                self.unary()
            }
            _ => self.power(),
        };
        self.depth -= 1;
        result
    }

    fn power(&mut self) -> Result<Expr, SyntaxError> {
        let base = self.atom()?;
        if *self.peek() == Token::Pow {
            self.next();
            let exponent = self.unary()?;
            return Ok(binary(BinaryOp::Pow, base, exponent));
        }
        Ok(base)
    }

    fn atom(&mut self) -> Result<Expr, SyntaxError> {
        let (token, span) = self.next();
        match token {
            Token::Number(v) => Ok(Expr {
                kind: ExprKind::Number(v),
                span,
            }),
            Token::Name(name) if *self.peek() == Token::Open => {
                self.next();
                let mut args = vec![self.sum()?];
                while *self.peek() == Token::Comma {
                    self.next();
                    args.push(self.sum()?);
                }
                if *self.peek() != Token::Close {
                    return Err(self.unexpected("`,` or `)`"));
                }
                let end = self.next().1.end;
                Ok(Expr {
                    kind: ExprKind::Call(name, args),
                    span: span.start..end,
                })
            }
            Token::Name(name) => Ok(Expr {
                kind: ExprKind::Name(name),
                span,
            }),
            Token::Open => {
                let inner = self.sum()?;
                if *self.peek() != Token::Close {
                    return Err(self.unexpected("`)`"));
                }
                let end = self.next().1.end;
                Ok(Expr {
                    kind: inner.kind,
                    span: span.start..end,
                })
            }
            other => {
                self.at -= usize::from(other != Token::End);
                Err(self.unexpected("a number, a name or `(`"))
            }
        }
    }
}

fn binary(op: BinaryOp, left: Expr, right: Expr) -> Expr {
    let span = left.span.start..right.span.end;
    Expr {
        kind: ExprKind::Binary(op, Box::new(left), Box::new(right)),
        span,
    }
}

/// Parses one expression; the whole text must be consumed.
pub fn parse(text: &str) -> Result<Expr, SyntaxError> {
    let mut parser = Parser {
        tokens: tokenize(text)?,
        at: 0,
        depth: 0,
    };
    if *parser.peek() == Token::End {
        return Err(SyntaxError {
            span: 0..text.len(),
            message: "the expression is empty".into(),
        });
    }
    let expr = parser.sum()?;
    if *parser.peek() != Token::End {
        return Err(parser.unexpected("an operator or the end of the expression"));
    }
    Ok(expr)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The expression written back with full parentheses.
    fn show(e: &Expr) -> String {
        match &e.kind {
            ExprKind::Number(v) => format!("{v}"),
            ExprKind::Name(n) => n.clone(),
            ExprKind::Neg(a) => format!("(-{})", show(a)),
            ExprKind::Binary(op, a, b) => {
                let o = match op {
                    BinaryOp::Add => "+",
                    BinaryOp::Sub => "-",
                    BinaryOp::Mul => "*",
                    BinaryOp::Div => "/",
                    BinaryOp::Pow => "^",
                };
                format!("({} {o} {})", show(a), show(b))
            }
            ExprKind::Call(f, args) => format!("{f}({})", args.iter().map(show).collect::<Vec<_>>().join(", ")),
        }
    }

    #[test]
    fn precedence_and_associativity() {
        let cases = [
            ("a + b * c", "(a + (b * c))"),
            ("a - b - c", "((a - b) - c)"),
            ("a / b / c", "((a / b) / c)"),
            ("-x^2", "(-(x ^ 2))"),
            ("x^-2", "(x ^ (-2))"),
            ("2^3^2", "(2 ^ (3 ^ 2))"),
            ("x**3 / 3", "((x ^ 3) / 3)"),
            ("sin(x_j - x_i)", "sin((x_j - x_i))"),
            ("max(a, b + 1) * -c", "(max(a, (b + 1)) * (-c))"),
            (
                "1e-3 * (v - v^3/3 - w + I)",
                "(0.001 * (((v - ((v ^ 3) / 3)) - w) + I))",
            ),
            ("+.5", "0.5"),
        ];
        for (text, want) in cases {
            assert_eq!(show(&parse(text).unwrap()), want, "{text}");
        }
    }

    #[test]
    fn spans_cover_their_text() {
        let text = "omega + K * coupling";
        let e = parse(text).unwrap();
        assert_eq!(e.span, 0..text.len());
        let ExprKind::Binary(_, _, right) = e.kind else {
            panic!()
        };
        assert_eq!(&text[right.span.clone()], "K * coupling");
    }

    #[test]
    fn syntax_errors_point_at_the_problem() {
        let cases = [
            ("", 0, "empty"),
            ("x +", 3, "expected a number, a name or `(`, found the end"),
            ("(x", 2, "expected `)`"),
            ("x y", 2, "expected an operator"),
            ("sin(x", 5, "`,` or `)`"),
            ("x $ 2", 2, "unexpected character `$`"),
            ("1.2.3", 0, "not a number"),
            ("x * )", 4, "found `)`"),
        ];
        for (text, at, what) in cases {
            let err = parse(text).unwrap_err();
            assert_eq!(err.span.start, at, "{text}: {err:?}");
            assert!(err.message.contains(what), "{text}: {}", err.message);
        }
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_stack_overflow() {
        let text = format!("{}x{}", "(".repeat(300), ")".repeat(300));
        assert!(parse(&text).unwrap_err().message.contains("deeper"));
        let text = format!("{}x", "-".repeat(300));
        assert!(parse(&text).unwrap_err().message.contains("deeper"));
        let text = "x^".repeat(300) + "x";
        assert!(parse(&text).unwrap_err().message.contains("deeper"));
        let text = format!("{}x{}", "(".repeat(100), ")".repeat(100));
        assert!(parse(&text).is_ok());
        // A long flat sum is refused by its length (its tree would be as deep).
        let text = "x + ".repeat(3000) + "x";
        assert!(parse(&text).unwrap_err().message.contains("longer than"));
    }
}
