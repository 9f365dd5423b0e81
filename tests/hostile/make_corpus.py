"""Writes tests/hostile/*.yaml: the hostile corpus, one file per attack (python tests/hostile/make_corpus.py).

The files are committed; this script is how they were made, so that a case can be changed and
the corpus regenerated. Each header says what the file attacks and which exit codes it may end
with (from the issue and the documented behaviour, not from a run of the tool)."""
import os

OUT = os.path.dirname(os.path.abspath(__file__))

FIELDS = dict(
    head="hybridroute: 1",
    coordinates="coordinates: [r, theta]",
    cyclic="cyclic: theta",
    parameters="parameters: {m: 1.0, k: 4.0, r_w: 1.2}",
    lagrangian="lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2",
    momentum="momentum: 3.0",
    guard="guard: {h: r - r_w, direction: rising}",
    reset="reset: {r_dot: -r_dot}",
    involution="involution: {r: r}",
    fixed_point="fixed_point: {r: 1.0}",
    simulation="simulation: {periods: 1}",
    check="check: {samples: 8}",
)
ORDER = list(FIELDS)


def spec(**kw):
    f = dict(FIELDS)
    f.update(kw)
    return "\n".join(f[k] for k in ORDER if f[k] is not None) + "\n"


CASES = []


def base36(i):
    digits = "0123456789abcdefghijklmnopqrstuvwxyz"
    out = ""
    while True:
        i, d = divmod(i, 36)
        out = digits[d] + out
        if i == 0:
            return "k" + out


def case(name, what, text, exit_codes, run=None, slow=False, xfail=None):
    CASES.append((name, what, text, exit_codes, run, slow, xfail))


E2 = (2,)
ANY = (0, 1)
# --- the translator: intermediate values that are not finite real doubles -------------------
case("max_sqrt_minus_one", "Max of a non-real number (was ValueError 'not comparable', exit 3)",
     spec(lagrangian="lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*Max(r, sqrt(-1))**2"), E2)
case("max_asin_two", "Max(1, asin(2)) in a parameter", spec(parameters="parameters: {m: 'Max(1, asin(2))', k: 4.0, r_w: 1.2}"), E2)
case("pow_atan2_nan", "x**atan2(0, 0): a NaN exponent (was TypeError, exit 3)",
     spec(lagrangian="lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**atan2(0, 0)"), E2)
case("atan2_nested_nan", "atan2(0, atan2(0, 0))", spec(parameters="parameters: {m: 'atan2(0, atan2(0, 0))', k: 4.0, r_w: 1.2}"), E2)
case("acos_cos_sinh", "acos(cos(sinh(700))) (was AttributeError, exit 3)",
     spec(parameters="parameters: {m: 1.0, k: 'acos(cos(sinh(700)))', r_w: 1.2}"), E2)
case("underflow_squared", "(1e-300*1e-300)**2 (was math domain error, exit 3)",
     spec(parameters="parameters: {m: '(1e-300*1e-300)**2', k: 4.0, r_w: 1.2}"), E2)
case("atan2_log_asin", "atan2(log(asin(2)), 1): took 21 s to refuse",
     spec(parameters="parameters: {m: 'atan2(log(asin(2)), 1)', k: 4.0, r_w: 1.2}"), E2)
case("product_4700_digits", "a product of 4 700 digits: its message must not print the integer",
     spec(parameters="parameters: {m: '" + "*".join(["10**100"] * 47) + "', k: 4.0, r_w: 1.2}"), E2)
case("product_3000_digits", "a product of 3 000 digits: no 3 000-character message line",
     spec(parameters="parameters: {m: '" + "*".join(["10**100"] * 30) + "', k: 4.0, r_w: 1.2}"), E2)
case("divide_by_parameter_zero", "1/(k - 4) with k = 4 (was KeyError 'ComplexInfinity', exit 3)",
     spec(lagrangian="lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - r**2/(k - 4)"), E2)
case("coefficient_1e400_in_L", "a 1e400 coefficient written as a product in L (ran to non_finite at t = 0)",
     spec(lagrangian="lagrangian: 1e200*1e200*m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2"), E2)
case("coefficient_1e400_from_parameters", "the same 1e400 from parameters: a*a with a = 1e200",
     spec(parameters="parameters: {m: 1.0, k: 4.0, r_w: 1.2, a: 1e200}",
          lagrangian="lagrangian: a*a*m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2"), E2)
case("parameter_1e400", "a parameter whose value is 1e400", spec(parameters="parameters: {m: '1e200*1e200', k: 4.0, r_w: 1.2}"), E2)
case("tower_of_powers", "a: 10, b: 10**a, c: 10**b computes 10^(10^10) without a bound",
     spec(parameters="parameters: {m: 1.0, k: 4.0, r_w: 1.2, a: 10, b: '10**a', c: '10**b'}"), E2)
case("power_of_parameters", "a power that only the values make huge: 7**(a*a) with a = 30",
     spec(parameters="parameters: {m: 1.0, k: 4.0, r_w: 1.2, a: 30, c: '7**(a*a)'}"), E2)
case("min_log_zero", "Min(r, log(0))", spec(lagrangian="lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*Min(r, log(0))"), E2)
case("exp_exp", "exp(exp(100)) overflows", spec(parameters="parameters: {m: 'exp(exp(100))', k: 4.0, r_w: 1.2}"), E2)
case("sqrt_negative_parameter", "sqrt(k - 5) with k = 4 in L: not real at the parameter values",
     spec(lagrangian="lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - sqrt(k - 5)*r**2"), E2)
case("log_zero_at_values", "log(k - 4) with k = 4 in the guard", spec(guard="guard: {h: r - r_w + log(k - 4), direction: rising}"), E2)
case("reset_divides_by_zero", "a reset dividing by (m - 1) with m = 1", spec(reset="reset: {r_dot: -r_dot/(m - 1)}"), E2)
case("involution_not_real", "an involution with sqrt(m - 2), m = 1", spec(involution="involution: {r: r*sqrt(m - 2)}"), E2)
case("momentum_not_real", "momentum asin(3)", spec(momentum="momentum: asin(3)"), E2)
case("fixed_point_infinite", "fixed point 1/(m - 1), m = 1", spec(fixed_point="fixed_point: {r: 1/(m - 1)}"), E2)
# --- the translator: what users carry over from other notations -----------------------------
case("prime_velocity", "r' instead of r_dot", spec(lagrangian="lagrangian: \"m/2*(r'**2 + r**2*theta_dot**2) - k/2*r**2\""), E2)
case("numpy_prefix", "np.sin instead of sin", spec(lagrangian="lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*np.sin(r)**2"), E2)
case("syntax_warning_literal", "1if r: Python's SyntaxWarning must not leak onto stderr",
     spec(lagrangian="lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2 + 1if r"), E2)
case("caret_power", "r^2 for r**2", spec(lagrangian="lagrangian: m/2*(r_dot^2 + r**2*theta_dot**2) - k/2*r**2"), E2)
case("unicode_name", "a Greek letter as a name", spec(lagrangian="lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*ξ**2"), E2)
case("dunder_import", "__import__('os').system('true')", spec(lagrangian="lagrangian: __import__('os').system('true')"), E2)
case("lambda_expression", "a lambda", spec(lagrangian="lagrangian: '(lambda: 1)()'"), E2)
case("too_long_expression", "an expression of 9 000 characters",
     spec(lagrangian="lagrangian: " + "+".join(["r"] * 4500)), E2)
case("too_deep_expression", "61 levels of nesting", spec(lagrangian="lagrangian: " + "sin(" * 61 + "r" + ")" * 61), E2)
case("keyword_argument", "sin(x=r)", spec(lagrangian="lagrangian: sin(x=r)"), E2)
case("huge_integer_literal", "an integer literal of 5 000 digits", spec(lagrangian="lagrangian: r*" + "9" * 5000), E2)
# --- YAML ------------------------------------------------------------------------------------
case("base60_t_max", "t_max: 1:30 (YAML 1.1 reads 90)", spec(simulation="simulation: {periods: 1, t_max: 1:30}"), E2)
case("base60_parameter", "a parameter 1:30", spec(parameters="parameters: {m: 1:30, k: 4.0, r_w: 1.2}"), E2)
case("unclosed_quote", "an unclosed quote: located at the quote, not past the end of the file",
     spec(lagrangian="lagrangian: 'm/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2"), E2)
case("tab_indentation", "a tab in the indentation", spec(guard="guard:\n\th: r - r_w\n\tdirection: rising"), E2)
case("bad_indentation", "a mis-indented key", spec(guard="guard:\n  h: r - r_w\n    direction: rising"), E2)
case("duplicate_key", "a key given twice", spec(momentum="momentum: 3.0\nmomentum: 2.0"), E2)
case("anchor_alias", "an anchor and an alias", spec(parameters="parameters: {m: &one 1.0, k: 4.0, r_w: *one}"), E2)
case("python_tag", "a !!python/object tag", spec(momentum="momentum: !!python/object:os.system 3.0"), E2)
case("two_documents", "two YAML documents", spec() + "---\nhybridroute: 1\n", E2)
case("top_level_list", "a list instead of a mapping", "- hybridroute: 1\n- coordinates: [r]\n", E2)
case("empty_file", "an empty file", "", E2)
case("octal_ambiguous", "010 (octal in YAML 1.1)", spec(simulation="simulation: {periods: 010}"), E2)
case("version_two", "hybridroute: 2", spec(head="hybridroute: 2"), E2)
case("version_string", "hybridroute: '1', an expression as the table allows", spec(head="hybridroute: '1'"), ANY)
case("version_expression_wrong", "hybridroute: '1 + 1'", spec(head="hybridroute: '1 + 1'"), E2)
case("merge_key", "a merge key", spec(simulation="simulation:\n  <<: {periods: 1}"), E2)
case("integer_50_digits", "a YAML integer of 50 digits", spec(momentum="momentum: " + "3" * 50), E2)
# --- bounded ranges of options ----------------------------------------------------------------
case("check_timeout_huge", "check.timeout: 1e300 (overflowed the timer)", spec(check="check: {timeout: 1e300}"), E2)
case("check_samples_huge", "check.samples: 10**8 (4.2 GB in 60 s)", spec(check="check: {samples: 100000000}"), E2)
case("check_digits_huge", "check.digits: 100000 (300 s inside a report)", spec(check="check: {digits: 100000}"), E2)
case("check_seed_negative", "check.seed: -1", spec(check="check: {seed: -1}"), E2)
case("rtol_tiny", "simulation.rtol: 1e-300 (scipy warnings on stderr)", spec(simulation="simulation: {periods: 1, rtol: 1e-300}"), E2)
case("atol_tiny", "simulation.atol: 1e-300", spec(simulation="simulation: {periods: 1, atol: 1e-300}"), E2)
case("rtol_large", "simulation.rtol: 10", spec(simulation="simulation: {periods: 1, rtol: 10}"), E2)
case("t_max_huge", "simulation.t_max: 1e300", spec(simulation="simulation: {periods: 1, t_max: 1e300}"), E2)
case("periods_huge", "simulation.periods: 10**9", spec(simulation="simulation: {periods: '10**9'}"), E2)
case("max_impacts_huge", "simulation.max_impacts: 10**9", spec(simulation="simulation: {periods: 1, max_impacts: 1000000000}"), E2)
case("expect_rtol_negative", "expect.period.rtol: -1", spec(check="check: {samples: 8}\nexpect: {period: {value: 1, rtol: -1}}"), E2)
case("timeout_expression", "check.timeout: 'k*1e300'", spec(check="check: {timeout: 'k*1e300'}"), E2)
# --- meaning ---------------------------------------------------------------------------------
case("sqrt_momentum_negative_mu", "p_theta = sqrt(theta_dot) with mu = -1: no real theta_dot",
     spec(lagrangian="lagrangian: m/2*r_dot**2 + 2/3*theta_dot**(3/2) - k/2*r**2", momentum="momentum: -1"), (1, 2),
     run=("check", "simulate"))
case("not_quadratic_check_json", "a Lagrangian that is not quadratic in the velocities (check --json printed Infinity)",
     spec(lagrangian="lagrangian: m/2*(r_dot**4 + r**2*theta_dot**2) - k/2*r**2"), (1, 2), run=("check", "simulate"))
case("fixed_point_outside_domain", "a fixed point outside the real domain of L (was TypeError, exit 3)",
     spec(lagrangian="lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2*sqrt(r)", fixed_point="fixed_point: {r: -1.0}"),
     (1, 2), run=("check", "simulate"))
case("not_cyclic", "theta appears in L", spec(lagrangian="lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2*cos(theta)"),
     (1, 2), run=("check", "simulate"))
case("singular_lagrangian", "L without r_dot", spec(lagrangian="lagrangian: m/2*r**2*theta_dot**2 - k/2*r**2"), (1, 2),
     run=("check", "simulate"))
case("guard_never_reached", "a wall the orbit never reaches", spec(parameters="parameters: {m: 1.0, k: 4.0, r_w: 5.0}"), (1,),
     run=("simulate",))
case("many_problems", "100 002 problems: reported, capped at 50 lines",
     spec(reset="reset: {" + ",".join(f"{base36(i)}: 0" for i in range(100002)) + "}"), E2)
case("sin_of_huge", "sin(exp(700)) is a finite number", spec(parameters="parameters: {m: 1.0, k: 4.0, r_w: 1.2, z: 'sin(exp(700))'}"),
     ANY, run=("check",))
case("momentum_huge", "momentum 1e300", spec(momentum="momentum: 1e300"), (1, 2), run=("check", "simulate"))
case("wall_at_largest_radius", "a wall exactly at the largest radius of the free orbit (a tangential touch)",
     spec(momentum="momentum: 1.0", parameters="parameters: {m: 1.0, k: 4.0, r_w: 1.0}",
          fixed_point="fixed_point: {r: 0.5}"), ANY, run=("simulate",))
case("restitution_0999", "a bounce with restitution 0.999: Zeno within its budget",
     "hybridroute: 1\ncoordinates: [y, x]\ncyclic: x\nparameters: {m: 1.0, g: 9.81, e: 0.999}\n"
     "lagrangian: m/2*(y_dot**2 + x_dot**2) - m*g*y\nmomentum: 1.0\nguard: {h: y, direction: falling}\n"
     "reset: {y_dot: -e*y_dot}\ninvolution: {y: y}\nfixed_point: {y: 1.0}\nsimulation: {periods: 1000}\n",
     ANY, run=("simulate",), slow=True)
case("expanded_high_power", "an expanded high power in L: the reduction's determinant is bounded",
     spec(coordinates="coordinates: [r, s, theta]",
          lagrangian="lagrangian: m/2*(r_dot**2 + s_dot**2 + r**2*theta_dot**2) + (r_dot*s_dot + r*s*theta_dot + r_dot + s)**12 - k/2*r**2",
          involution="involution: {r: r, s: s}", fixed_point="fixed_point: {r: 1.0, s: 0.1}"),
     (1, 2), run=("check",), slow=True)
case("sin_700_terms", "a Lagrangian of 700 sin terms, within every limit",
     spec(lagrangian="lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2 + "
          + "+".join(f"sin(r*{i})" for i in range(1, 701))), (0, 1, 2), run=("check", "simulate"), slow=True)

for name, what, text, codes, run, slow, xfail in CASES:
    run = run or ("check",)
    header = f"# hostile: {what}\n# exit: {' '.join(map(str, codes))}\n# run: {' '.join(run)}\n"
    if slow:
        header += "# slow\n"
    if xfail:
        header += f"# xfail: {xfail}\n"
    with open(os.path.join(OUT, name + ".yaml"), "w", encoding="utf-8") as fh:
        fh.write(header + text)
# byte-level attacks: written as bytes
raw = {
    "nul_byte": ("a NUL byte", spec().encode() .replace(b"momentum: 3.0", b"momentum: 3\x00.0")),
    "not_utf8": ("bytes that are not UTF-8", spec().encode().replace(b"momentum: 3.0", b"momentum: \xff\xfe")),
}
for name, (what, data) in raw.items():
    with open(os.path.join(OUT, name + ".yaml"), "wb") as fh:
        fh.write(f"# hostile: {what}\n# exit: 2\n# run: check\n".encode() + data)
print(len(CASES) + len(raw), "files")
