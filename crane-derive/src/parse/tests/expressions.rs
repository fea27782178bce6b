//! Expression parser: precedence, numbers, positions, errors, nesting bound.

use super::*;

#[test]
fn precedence_and_associativity() {
    let cases = [
        ("1+2*3", "(+ 1 (* 2 3))"),
        ("1*2+3", "(+ (* 1 2) 3)"),
        ("a-b-c", "(- (- a b) c)"),
        ("a-b+c", "(+ (- a b) c)"),
        ("a/b/c", "(/ (/ a b) c)"),
        ("a/b*c", "(* (/ a b) c)"),
        ("2^3^2", "(^ 2 (^ 3 2))"),
        ("-x^2", "(neg (^ x 2))"),
        ("-2^2", "(neg (^ 2 2))"),
        ("x^-2", "(^ x (neg 2))"),
        ("x^-y^2", "(^ x (neg (^ y 2)))"),
        ("-a*b", "(* (neg a) b)"),
        ("a*-b", "(* a (neg b))"),
        ("a - -b", "(- a (neg b))"),
        ("--a", "(neg (neg a))"),
        ("a^b*c", "(* (^ a b) c)"),
        ("c*a^b", "(* c (^ a b))"),
        ("(a+b)*c", "(* (+ a b) c)"),
        ("(a+b)^2", "(^ (+ a b) 2)"),
        ("sin(q)^2", "(^ (sin q) 2)"),
        ("-sin(q)", "(neg (sin q))"),
        ("sqrt(abs(x - 1))", "(sqrt (abs (- x 1)))"),
        ("exp(ln(tan(cos(q))))", "(exp (ln (tan (cos q))))"),
        ("2*dq", "(* 2 dq)"),
        (" a\t+\nb ", "(+ a b)"),
    ];
    for (src, want) in cases {
        assert_eq!(tree(src), want, "{src}");
    }
}

#[test]
fn values_follow_math_conventions() {
    let v = |src: &str| eval(&parse(src).unwrap(), &|_| 3.0);
    assert_eq!(v("2^3^2"), 512.0);
    assert_eq!(v("-2^2"), -4.0);
    assert_eq!(v("2^-1"), 0.5);
    assert_eq!(v("8/4/2"), 1.0);
    assert_eq!(v("1 - 2 - 3"), -4.0);
    assert_eq!(v("pi"), std::f64::consts::PI);
    assert_eq!(v("2*pi"), 2.0 * std::f64::consts::PI);
    assert_eq!(v("a*x^2"), 27.0);
}

#[test]
fn number_formats() {
    for (src, want) in [
        ("1", 1.0),
        ("1.5", 1.5),
        ("1e-3", 1e-3),
        ("2.5E+4", 2.5e4),
        ("6.02e23", 6.02e23),
        ("0.000", 0.0),
        ("007", 7.0),
    ] {
        match parse(src).unwrap() {
            Expr::Num(v, p) => {
                assert_eq!(v, want, "{src}");
                assert_eq!(p, flat(0));
            }
            e => panic!("{src}: {e:?}"),
        }
    }
}

#[test]
fn node_positions() {
    let e = parse("a + sin(-q)").unwrap();
    let Expr::Bin(BinOp::Add, a, call, p) = e else {
        panic!()
    };
    assert_eq!((p, a.pos(), call.pos()), (flat(0), flat(0), flat(4)));
    let Expr::Call(_, neg, _) = *call else {
        panic!()
    };
    assert_eq!(neg.pos(), flat(8));
    let Expr::Neg(q, _) = *neg else { panic!() };
    assert_eq!(q.pos(), flat(9));
}

/// Each error kind, with the offset of the offending token.
#[test]
fn expression_errors_are_located() {
    let cases: [(&str, usize, &str); 16] = [
        ("dleta1 + 1", 0, "unknown identifier `dleta1`"),
        ("a + xx", 4, "did you mean `x`?"),
        ("a + zzzzzz", 4, "(declared: a, b, c, x, y, q, dq)"),
        ("sin(a, b)", 0, "`sin` takes 1 argument, got 2"),
        ("2*cos()", 2, "`cos` takes 1 argument, got 0"),
        ("sine(a)", 0, "unknown function `sine`; did you mean `sin`?"),
        ("max(a)", 0, "unknown function `max` (known: sin, cos"),
        ("a(b)", 0, "`a` is a parameter, not a function"),
        ("a + sin", 4, "`sin` is a function"),
        (
            "a +",
            3,
            "expected a number, a name, `-` or `(`, found the end of the expression",
        ),
        ("a * )", 4, "found `)`"),
        ("(a + b", 6, "expected `)` to close the `(` at 1:1"),
        ("a b", 2, "no implicit multiplication"),
        ("a)", 1, "has no matching `(`"),
        ("a ** 2", 2, "write powers with `^`"),
        ("", 0, "found the end of the expression"),
    ];
    for (src, at, msg) in cases {
        let errs = parse(src).unwrap_err();
        assert_eq!(errs.len(), 1, "{src}: {errs:?}");
        let (got_at, got_msg) = &errs[0];
        assert_eq!(*got_at, at, "{src}: {got_msg}");
        assert!(got_msg.contains(msg), "{src}: {got_msg}");
    }
}

#[test]
fn every_unknown_identifier_is_reported() {
    let errs = parse("foo + a*bar - baz^2").unwrap_err();
    let at: Vec<usize> = errs.iter().map(|e| e.0).collect();
    assert_eq!(at, [0, 8, 14]);
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let n = 100_000;
    let inputs = [
        format!("{}1{}", "(".repeat(n), ")".repeat(n)),
        format!("{}1", "-".repeat(n)),
        format!("{}1", "1+".repeat(n)),
        format!("{}2", "2^".repeat(n)),
        format!("{}1{}", "sin(".repeat(n), ")".repeat(n)),
        format!("{}1{}", "(".repeat(n), ")".repeat(n - 1)),
    ];
    for src in &inputs {
        let errs = parse(src).unwrap_err();
        assert!(errs[0].1.contains("nested too deeply"), "{}", errs[0].1);
    }
    // Just inside the bound is fine.
    let ok = format!("{}1", "1+".repeat(MAX_DEPTH - 1));
    assert!(parse(&ok).is_ok());
}
