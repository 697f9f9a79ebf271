import { fireEvent, render, screen } from "@testing-library/react";
import { useState } from "react";
import { TabList } from "./TabList";

const TABS = [["a", "Outline"], ["b", "Code"], ["c", "Picture"]] as const;

function Harness() {
  const [v, setV] = useState<"a" | "b" | "c">("a");
  return <TabList label="Views" tabs={TABS} value={v} onChange={setV} idPrefix="t" controls="panel" />;
}

describe("tab list", () => {
  it("is one Tab stop, and the arrows, Home and End move the selection and the focus", () => {
    render(<Harness />);
    const tab = (name: string) => screen.getByRole("tab", { name });
    expect(tab("Outline")).toHaveAttribute("tabindex", "0");
    expect(tab("Code")).toHaveAttribute("tabindex", "-1");
    tab("Outline").focus();
    fireEvent.keyDown(tab("Outline"), { key: "ArrowRight" });
    expect(tab("Code")).toHaveAttribute("aria-selected", "true");
    expect(tab("Code")).toHaveFocus();
    expect(tab("Outline")).toHaveAttribute("tabindex", "-1");
    fireEvent.keyDown(tab("Code"), { key: "End" });
    expect(tab("Picture")).toHaveFocus();
    fireEvent.keyDown(tab("Picture"), { key: "ArrowRight" });
    expect(tab("Outline")).toHaveAttribute("aria-selected", "true");
    fireEvent.keyDown(tab("Outline"), { key: "ArrowLeft" });
    expect(tab("Picture")).toHaveFocus();
    fireEvent.keyDown(tab("Picture"), { key: "Home" });
    expect(tab("Outline")).toHaveFocus();
    expect(tab("Outline")).toHaveAttribute("id", "t-a");
    expect(tab("Outline")).toHaveAttribute("aria-controls", "panel");
  });
});
