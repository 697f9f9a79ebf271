import { fireEvent, render, screen } from "@testing-library/react";
import type { Json, JsonObject } from "../api/types";
import { DataPanels } from "./DataPanels";

const LABEL = /how sure the bot must be/i;

describe("data panels: the classifier's threshold", () => {
  it("shows the default when the document sets none, and writes nlu.threshold", () => {
    const changes: Json[] = [];
    const doc: JsonObject = { dmpl: "1.0", intents: { yes: ["yes"] }, main: { "@act": "`hi`" } };
    render(<DataPanels doc={doc} issues={[]} onChange={(d) => changes.push(d)} />);
    const field = screen.getByLabelText(LABEL);
    expect(field).toHaveValue(0.3);
    fireEvent.change(field, { target: { value: "0.45" } });
    expect(changes).toEqual([{ ...doc, nlu: { threshold: 0.45 } }]);
  });

  it("shows the document's value and the validator's words at /nlu", () => {
    const doc: JsonObject = { dmpl: "1.0", nlu: { threshold: 1.5 }, main: { "@act": "`hi`" } };
    const issues = [{ pointer: "/nlu/threshold", at: "/nlu/threshold", message: "the threshold must be between 0 and 1", severity: "error" as const, suggestion: "1" }];
    render(<DataPanels doc={doc} issues={issues} onChange={() => undefined} />);
    expect(screen.getByLabelText(LABEL)).toHaveValue(1.5);
    expect(screen.getByText(/must be between 0 and 1 — suggestion: 1/)).toBeInTheDocument();
  });
});
