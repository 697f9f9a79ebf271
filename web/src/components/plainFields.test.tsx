import { cleanup, fireEvent, render, screen } from "@testing-library/react";
import { useState } from "react";
import type { Json } from "../api/types";
import { ConditionField, TemplateField, ValueField } from "./plainFields";

afterEach(cleanup);

function Holder({ initial, kind }: { initial: Json | undefined; kind: "say" | "value" | "cond" }) {
  const [v, setV] = useState<Json | undefined>(initial);
  return (
    <>
      {kind === "say" && <TemplateField label="Say" value={v} onChange={setV} known={["size"]} />}
      {kind === "value" && <ValueField label="Value" value={v} onChange={setV} known={["size"]} />}
      {kind === "cond" && <ConditionField value={v} onChange={setV} intents={{ yes: ["yes"] }} onIntents={(_i, c) => setV(c)} known={["size"]} />}
      <pre data-testid="json">{JSON.stringify(v ?? null)}</pre>
    </>
  );
}

const json = () => JSON.parse(screen.getByTestId("json").textContent ?? "null") as Json;

describe("the writer's fields", () => {
  it("Say: a template compiles, a broken one says why at the field and changes nothing", () => {
    render(<Holder initial="`Hello`" kind="say" />);
    const box = screen.getByLabelText("Say");
    fireEvent.change(box, { target: { value: "One {size} coffee" } });
    expect(json()).toEqual(["+", "`One `", ["to_str", "size"], "` coffee`"]);
    fireEvent.change(box, { target: { value: "One {big size} coffee" } });
    expect(screen.getByRole("status").textContent).toMatch(/needs a variable name between the braces/);
    expect(box.getAttribute("aria-invalid")).toBe("true");
    expect(json()).toEqual(["+", "`One `", ["to_str", "size"], "` coffee`"]);
    fireEvent.change(box, { target: { value: "One {sise} coffee" } });
    expect(screen.getByText(/is not a variable this policy sets/).textContent).toMatch(/did you mean \{size\}/);
  });
  it("Value: text and a variable are chosen apart", () => {
    render(<Holder initial="`small`" kind="value" />);
    expect((screen.getByLabelText("Value") as HTMLInputElement).value).toBe("small");
    fireEvent.change(screen.getByLabelText("Value: kind of value"), { target: { value: "variable" } });
    fireEvent.change(screen.getByLabelText("Value"), { target: { value: "size" } });
    expect(json()).toBe("size");
    fireEvent.change(screen.getByLabelText("Value"), { target: { value: "my size" } });
    expect(screen.getByRole("status").textContent).toMatch(/not a variable name/);
    expect(json()).toBe("size");
  });
  it("Condition: typed in the readable syntax, with the mistake's place at the field", () => {
    render(<Holder initial={["==", "size", "`large`"]} kind="cond" />);
    fireEvent.change(screen.getByLabelText("Only when"), { target: { value: "typed" } });
    const box = screen.getByLabelText("Condition") as HTMLInputElement;
    expect(box.value).toBe('size == "large"');
    fireEvent.change(box, { target: { value: 'size == "large" and milk != null' } });
    expect(json()).toEqual(["&&", ["==", "size", "`large`"], ["!=", "milk", null]]);
    fireEvent.change(box, { target: { value: "size < 2 < 3" } });
    expect(screen.getByRole("status").textContent).toMatch(/do not chain/);
  });
  it("The user says: words become an intent", () => {
    let intents: unknown = null;
    function WithIntents() {
      const [v, setV] = useState<Json | undefined>(["input", "`yes`"]);
      return <ConditionField value={v} onChange={setV} intents={{ yes: ["yes"] }} onIntents={(i, c) => { intents = i; setV(c); }} known={[]} />;
    }
    render(<WithIntents />);
    fireEvent.change(screen.getByLabelText("The user says (an intent, or new words)"), { target: { value: "small please" } });
    fireEvent.click(screen.getByRole("button", { name: "Make “small please” an intent" }));
    expect(intents).toEqual({ yes: ["yes"], small_please: ["small please"] });
  });
});
