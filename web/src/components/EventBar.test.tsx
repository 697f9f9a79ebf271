import { cleanup, fireEvent, render, screen } from "@testing-library/react";
import { afterEach, describe, expect, it, vi } from "vitest";
import { EventBar } from "./EventBar";

afterEach(cleanup);

describe("the backend's events in the chat", () => {
  it("sends the event of a button, and any event typed in the free field", () => {
    const sent: string[] = [];
    render(<EventBar events={["query_failure", "query_success"]} disabled={false} onSend={(e) => sent.push(e)} />);
    fireEvent.click(screen.getByRole("button", { name: "The backend reports query_success" }));
    const field = screen.getByLabelText("Another backend event");
    const send = screen.getByRole("button", { name: "Send event" }) as HTMLButtonElement;
    expect(send.disabled).toBe(true);  // nothing typed
    fireEvent.change(field, { target: { value: "  booking_failed " } });
    fireEvent.click(send);
    expect(sent).toEqual(["query_success", "booking_failed"]);
    expect((field as HTMLInputElement).value).toBe("");
  });

  it("sends nothing while the conversation cannot take input", () => {
    const onSend = vi.fn();
    render(<EventBar events={["query_success"]} disabled onSend={onSend} />);
    const button = screen.getByRole("button", { name: "The backend reports query_success" }) as HTMLButtonElement;
    expect(button.disabled).toBe(true);
    expect(onSend).not.toHaveBeenCalled();
  });
});
