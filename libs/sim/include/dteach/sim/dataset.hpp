// Placeholder: randomized datasets land with issue 4.
#pragma once
