import { placeErrors } from "./textErrors";

describe("text syntax errors", () => {
  const text = "Plan depth 3\r\nInitialize\r\n  x <- \r\nend Initialize\r\n";
  it("quotes the line and points at the column", () => {
    const [e] = placeErrors("bad.dmpl", text, [{ pointer: "", message: "expected a number", line: 3, column: 8 }]);
    expect(e).toEqual({ where: "bad.dmpl, line 3, column 8", message: "expected a number", excerpt: "  x <- ", caret: 7 });
  });
  it("says only the file when there is no place, and only the line without a column", () => {
    const got = placeErrors("a.dmpl", text, [{ pointer: "", message: "empty" }, { pointer: "", message: "m", line: 2 }]);
    expect(got.map((g) => [g.where, g.excerpt, g.caret])).toEqual([["a.dmpl", null, null], ["a.dmpl, line 2", "Initialize", null]]);
  });
  it("keeps the column in view on a long line", () => {
    const long = "x".repeat(300) + "!" + "y".repeat(300);
    const [e] = placeErrors("l.dmpl", long, [{ pointer: "", message: "bad", line: 1, column: 301 }]);
    expect(e.excerpt!.length).toBeLessThanOrEqual(121);
    expect(e.excerpt![e.caret!]).toBe("!");
  });
});
