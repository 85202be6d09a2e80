/**
 * The Emscripten glue (embind) of xatlas-web (2019) and of three's Basis transcoder (KTX2) builds small
 * functions from source text with `new Function` while the module initialises. The app's
 * Content-Security-Policy forbids that ('unsafe-eval' is not allowed, only 'wasm-unsafe-eval'), so an eval-free
 * stand-in for the global `Function` constructor returns closures that do what the generated source would:
 * - `createNamedFunction` (2019): `function NAME() { return body.apply(this, arguments); }`;
 * - `makeDynCaller` (2019): `function dynCall_SIG_PTR(a1, …) { return dynCall(rawFunction, a1, …); }`;
 * - `craftInvokerFunction` (both): the wrapper of a bound C++ function: check the argument count, convert each
 *   argument (and `this`) to its wire type, call, run the destructors, convert the result back;
 * - `__emval_get_method_caller` (Basis): C++ calling a JS function, method or constructor.
 * Any other source text throws, naming its parameters: a newer glue must be looked at, not guessed.
 */

/**
 * Makes the stand-in for `original` (the real `Function`). Self-contained — it refers to nothing outside
 * itself — because its source also runs in three's KTX2 blob worker ({@link EVAL_FREE_FUNCTION_PRELUDE}).
 */
export function makeEvalFreeFunction(original: FunctionConstructor): FunctionConstructor {
  type AnyFunction = (this: unknown, ...args: unknown[]) => unknown;
  interface WireType {
    toWireType(destructors: unknown[] | null, value: unknown): unknown;
    fromWireType(wire: unknown): unknown;
  }
  const INVOKER = ['throwBindingError', 'invoker', 'fn', 'runDestructors', 'retType', 'classParam'];

  /** The factory craftInvokerFunction applies to its values (in the order of `params`) to get the invoker. */
  const invokerFactory = (params: readonly string[], body: string, named: boolean): AnyFunction => {
    const first = named ? 1 : 0;
    const argCount = params.filter((p) => /^argType\d+$/.test(p)).length;
    const isMethod = body.includes('var thisWired = classParam');
    const destructorStack = body.includes('var destructors = [];');
    const returns = body.includes('var ret = retType');
    const parsedName = /throwBindingError\('function (.*) called with '/.exec(body)?.[1] ?? 'function';
    // Per-argument destructors ("thisWired_dtor", "arg0Wired_dtor"): the wired value's index in the call.
    const dtors: { param: number; wired: number }[] = [];
    params.forEach((p, i) => {
      const m = /^(thisWired|arg(\d+)Wired)_dtor$/.exec(p);
      if (m) dtors.push({ param: i, wired: m[2] === undefined ? 0 : Number(m[2]) + (isMethod ? 1 : 0) });
    });
    return (...values: unknown[]) => {
      const humanName = named ? String(values[0]) : parsedName;
      const [throwBindingError, invoker, fn, runDestructors, retType, classParam] = values.slice(first) as [
        AnyFunction,
        AnyFunction,
        unknown,
        AnyFunction,
        WireType,
        WireType,
      ];
      const start = first + INVOKER.length;
      const argTypes = values.slice(start, start + argCount) as WireType[];
      const dtorFns = dtors.map((d) => ({ fn: values[d.param] as AnyFunction, wired: d.wired }));
      return function invoke(this: unknown, ...args: unknown[]) {
        if (args.length !== argCount)
          throwBindingError(
            `function ${humanName} called with ${args.length} arguments, expected ${argCount}${named ? '' : ' args!'}`,
          );
        const destructors: unknown[] | null = destructorStack ? [] : null;
        const wired: unknown[] = [];
        if (isMethod) wired.push(classParam.toWireType(destructors, this));
        for (let i = 0; i < argCount; i++) wired.push(argTypes[i].toWireType(destructors, args[i]));
        const rv = invoker(fn, ...wired);
        if (destructors) runDestructors(destructors);
        else for (const d of dtorFns) d.fn(wired[d.wired]);
        return returns ? retType.fromWireType(rv) : undefined;
      };
    };
  };

  /** `__emval_get_method_caller` (Basis): calls a JS method or constructor with arguments read from the heap. */
  const methodCallerFactory = (params: readonly string[], body: string): AnyFunction => {
    const offsets: number[] = [];
    for (const m of body.matchAll(/var arg(\d+) = argType\d+\.readValueFromPointer\(args(?:\+(\d+))?\);/g))
      offsets[Number(m[1])] = m[2] === undefined ? 0 : Number(m[2]);
    const argCount = params.filter((p) => /^argType\d+$/.test(p)).length;
    if (offsets.length !== argCount) throw new EvalError('eval-free embind: unexpected method caller source');
    const construct = body.includes('var rv = new func(');
    const withObject = body.includes('var rv = func.call(obj');
    const returns = params.includes('emval_returnValue');
    return (...values: unknown[]) => {
      const retType = values[0];
      const argTypes = values.slice(1, 1 + argCount) as { readValueFromPointer(pointer: number): unknown }[];
      const returnValue = (returns ? values[1 + argCount] : null) as AnyFunction | null;
      return (obj: unknown, func: unknown, destructorsRef: unknown, args: unknown) => {
        const read = argTypes.map((t, i) => t.readValueFromPointer((args as number) + offsets[i]));
        const f = func as AnyFunction & (new (...a: unknown[]) => unknown);
        const rv = construct ? new f(...read) : withObject ? f.call(obj, ...read) : f.call(read[0], ...read.slice(1));
        return returnValue ? returnValue(retType, destructorsRef, rv) : undefined;
      };
    };
  };

  /** Called with or without `new`, with parameter names and then the body, like `Function`. */
  function evalFreeFunction(...source: string[]): AnyFunction {
    const body = source.length > 0 ? source[source.length - 1] : '';
    const params = source.slice(0, -1);
    if (params.length === 1 && params[0] === 'body' && body.includes('return body.apply(this, arguments);')) {
      return (target) =>
        function named(this: unknown, ...args: unknown[]) {
          return (target as AnyFunction).apply(this, args);
        };
    }
    if (params.length === 2 && params[0] === 'dynCall' && params[1] === 'rawFunction') {
      return (dynCall, rawFunction) =>
        (...args: unknown[]) =>
          (dynCall as AnyFunction)(rawFunction, ...args);
    }
    if (params[0] === 'retType' && body.includes('return function (obj, func, destructorsRef, args)'))
      return methodCallerFactory(params, body);
    const named = params[0] === 'humanName';
    if (INVOKER.every((name, i) => params[i + (named ? 1 : 0)] === name)) return invokerFactory(params, body, named);
    throw new EvalError(`generated code that the eval-free embind does not know: Function(${params.join(', ')})`);
  }
  // embind's `new_` checks `constructor instanceof Function` and builds on `Function.prototype`.
  evalFreeFunction.prototype = original.prototype;
  return evalFreeFunction as unknown as FunctionConstructor;
}

/** Runs `init` (synchronous) with the eval-free `Function` in place, and puts the real one back after. */
export function withEmbindWithoutEval<T>(init: () => T): T {
  const scope = globalThis as { Function: FunctionConstructor };
  const original = scope.Function;
  scope.Function = makeEvalFreeFunction(original);
  try {
    return init();
  } finally {
    scope.Function = original;
  }
}

/**
 * Source to put before three's basis_transcoder.js in its blob worker: from there on that worker's `Function`
 * is the stand-in (the worker runs nothing else that builds code from strings).
 */
export const EVAL_FREE_FUNCTION_PRELUDE = `globalThis.Function = (${makeEvalFreeFunction.toString()})(globalThis.Function);\n`;
