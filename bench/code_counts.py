"""Lines and decision nodes of build_motion, the streamer and the planner node: python bench/code_counts.py ROOT [ROOT ...].

Decision nodes: if/elif, for, while, except, conditional expressions, each extra and/or operand, comprehensions
and their ifs (ast).
"""
import ast, sys

def branches(node):
    n = 0
    for x in ast.walk(node):
        if isinstance(x, (ast.If, ast.For, ast.While, ast.IfExp, ast.ExceptHandler, ast.AsyncFor)):
            n += 1
        elif isinstance(x, ast.BoolOp):
            n += len(x.values) - 1
        elif isinstance(x, ast.comprehension):
            n += 1 + len(x.ifs)
    return n

def func(path, name):
    tree = ast.parse(open(path).read())
    for x in ast.walk(tree):
        if isinstance(x, ast.FunctionDef) and x.name == name:
            return x.end_lineno - x.lineno + 1, branches(x)

def module(path):
    src = open(path).read()
    tree = ast.parse(src)
    return len(src.splitlines()), branches(tree)

for root in sys.argv[1:]:
    p = f"{root}/src/flexaxis_planner/flexaxis_planner"
    print(root)
    print("  build_motion (lines, branches):", func(f"{p}/laws.py", "build_motion"))
    print("  laws.py module:", module(f"{p}/laws.py"))
    print("  streamer.py module:", module(f"{p}/streamer.py"))
    t = ast.parse(open(f"{p}/streamer.py").read())
    for x in t.body:
        if isinstance(x, ast.ClassDef) and x.name == "SetpointStreamer":
            print("  SetpointStreamer class (lines, branches, methods):", x.end_lineno - x.lineno + 1, branches(x),
                  sum(isinstance(y, ast.FunctionDef) for y in x.body))
        if isinstance(x, ast.ClassDef) and x.name == "Preemption":
            print("  Preemption.plan:", [(y.end_lineno - y.lineno + 1, branches(y)) for y in x.body if isinstance(y, ast.FunctionDef)])
    print("  ros/node.py module:", module(f"{p}/ros/node.py"))
    import os
    if os.path.exists(f"{p}/bases/plans.py"):
        print("  bases/plans.py module:", module(f"{p}/bases/plans.py"))
        print("  law_table.py module:", module(f"{p}/law_table.py"))
        print("  motion.py module:", module(f"{p}/motion.py"))
