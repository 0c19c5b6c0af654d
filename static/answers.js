// "Check your answer": POST {exercise, quantity, answer} (or {robot, ...}) to /api/check and show its
// feedback inline.

function describeError(status, body) {
  if (status === 404) return "The answer checker is not available on this server yet.";
  const detail = body?.detail;
  if (Array.isArray(detail)) {
    return detail.map((d) => `${(d.loc || []).slice(1).join(".") || "answer"}: ${d.msg}`).join("\n");
  }
  if (typeof detail === "string") return detail;
  return `The checker answered HTTP ${status}.`;
}

// What the answer is about: an exercise of the exam, a preset robot, a robot described on the page, or
// a redundancy problem (the body of its route, in a JSON script on the page) or a gain condition (same).
function subject(form) {
  if (form.dataset.redundancyJson) {
    return { redundancy: JSON.parse(document.getElementById(form.dataset.redundancyJson).textContent) };
  }
  if (form.dataset.conditionJson) {
    return { condition: JSON.parse(document.getElementById(form.dataset.conditionJson).textContent) };
  }
  if (form.dataset.robot) return { robot: form.dataset.robot };
  if (form.dataset.robotJson) {
    return { robot: JSON.parse(document.getElementById(form.dataset.robotJson).textContent) };
  }
  return { exercise: Number(form.dataset.exercise) };
}

async function check(form) {
  const output = form.querySelector("output");
  const answer = form.elements.answer.value; // untrimmed: error columns count from the box's first character
  output.className = "feedback";
  if (!answer.trim()) {
    output.textContent = "Type an expression first.";
    return;
  }
  output.textContent = "Checking…";
  try {
    const response = await fetch("/api/check", {
      method: "POST",
      headers: { "Content-Type": "application/json" },
      body: JSON.stringify({ ...subject(form), quantity: form.dataset.quantity, answer }),
    });
    const body = await response.json().catch(() => null);
    if (!response.ok) {
      output.classList.add("error");
      output.textContent = describeError(response.status, body);
      return;
    }
    output.classList.add(body.correct ? "correct" : "wrong");
    output.textContent = (body.correct ? "✓ " : "✗ ") + (body.feedback ?? "");
    if (body.answer_read_as) {
      const read = document.createElement("span");
      read.className = "read-as";
      read.append("Read as: ");
      const code = document.createElement("code");
      code.textContent = body.answer_read_as;
      read.append(code);
      output.append(read);
    }
  } catch {
    output.classList.add("error");
    output.textContent = "Could not reach the checker.";
  }
}

// The box grows with its answer (answers run to 60-90 characters).
function fit(box) {
  box.style.height = "auto";
  box.style.height = `${box.scrollHeight + 2}px`;
}

export function initAnswers() {
  for (const form of document.querySelectorAll("form.answer")) {
    const box = form.elements.answer;
    form.addEventListener("submit", (event) => {
      event.preventDefault();
      check(form);
    });
    box.addEventListener("input", () => fit(box));
    box.addEventListener("keydown", (event) => {
      if (event.key === "Enter" && !event.shiftKey && !event.isComposing) {
        event.preventDefault();
        form.requestSubmit();
      }
    });
  }
}
