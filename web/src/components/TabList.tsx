import { useRef, type CSSProperties, type KeyboardEvent } from "react";

interface Props<T extends string> {
  label: string;
  tabs: readonly (readonly [T, string])[];
  value: T;
  onChange: (tab: T) => void;
  /** Gives each tab the id `${idPrefix}-${tab}` (for its panel's aria-labelledby). */
  idPrefix?: string;
  controls?: string;
  style?: CSSProperties;
}

/**
 * A row of tabs in the WAI-ARIA pattern: one Tab stop (the selected tab), ←/→ move between tabs
 * and select them, Home/End go to the first/last.
 */
export function TabList<T extends string>({ label, tabs, value, onChange, idPrefix, controls, style }: Props<T>) {
  const buttons = useRef(new Map<T, HTMLButtonElement>());
  const onKey = (e: KeyboardEvent) => {
    const i = tabs.findIndex(([t]) => t === value);
    const n = tabs.length;
    let j: number;
    if (e.key === "ArrowRight") j = (i + 1) % n;
    else if (e.key === "ArrowLeft") j = (i - 1 + n) % n;
    else if (e.key === "Home") j = 0;
    else if (e.key === "End") j = n - 1;
    else return;
    e.preventDefault();
    const next = tabs[j][0];
    onChange(next);
    buttons.current.get(next)?.focus();
  };
  return (
    <div className="tabs" role="tablist" aria-label={label} onKeyDown={onKey} style={style}>
      {tabs.map(([t, text]) => (
        <button
          key={t}
          ref={(el) => {
            if (el) buttons.current.set(t, el);
            else buttons.current.delete(t);
          }}
          role="tab"
          id={idPrefix ? `${idPrefix}-${t}` : undefined}
          aria-selected={value === t}
          aria-controls={controls}
          tabIndex={value === t ? 0 : -1}
          onClick={() => onChange(t)}
        >
          {text}
        </button>
      ))}
    </div>
  );
}
