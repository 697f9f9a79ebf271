import { fireEvent, render, screen } from "@testing-library/react";
import type { Json } from "../api/types";
import { ReplyFields, isReply } from "./ReplyFields";

const FILLED = {
  "`intent`": ["+", "`statement.cake.ready.`", ["to_str", "flavor"]],
  "`text`": ["+", "`Your `", ["to_str", "flavor"], "` cake is ready!`"],
};

describe("a learned reply: its words and its action label", () => {
  it("is a reply with plain words or with words filled from what the user named", () => {
    expect(isReply({ "`intent`": "`acknowledgement`", "`text`": "`Sure.`" })).toBe(true);
    expect(isReply(FILLED)).toBe(true);
    expect(isReply({ "`intent`": ["len", "x"], "`text`": "`Sure.`" })).toBe(false);
    expect(isReply("`Sure.`")).toBe(false);
  });

  it("shows a filled reply as its template and writes the edit back as one", () => {
    const changes: Json[] = [];
    render(<ReplyFields payload={FILLED} known={["flavor"]} onChange={(v) => changes.push(v)} />);
    const words = screen.getByLabelText("Say (the words)");
    expect(words).toHaveValue("Your {flavor} cake is ready!");
    expect(screen.getByLabelText("Action (the intent the scores compare)")).toHaveValue("statement.cake.ready.{flavor}");
    fireEvent.change(words, { target: { value: "One {flavor} cake, ready!" } });
    expect(changes).toEqual([{ ...FILLED, "`text`": ["+", "`One `", ["to_str", "flavor"], "` cake, ready!`"] }]);
  });
});
